#include "server/jobs/job_pool.hpp"

#include <chrono>

namespace server::jobs {

namespace {
thread_local std::uint64_t current_job = 0;
std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}
constexpr std::size_t kKeptFinishedJobs = 200;
}  // namespace

const char* to_string(JobState state) {
  switch (state) {
    case JobState::queued: return "queued";
    case JobState::running: return "running";
    case JobState::done: return "done";
    case JobState::failed: return "failed";
  }
  return "failed";
}

JobPool::JobPool(int workers, std::size_t queue_limit, Listener on_change)
    : on_change_(std::move(on_change)), queue_limit_(queue_limit) {
  if (workers < 1) workers = 1;
  for (int i = 0; i < workers; ++i) threads_.emplace_back([this] { worker(); });
}

JobPool::~JobPool() { shutdown(); }

void JobPool::notify(const JobInfo& info) {
  if (on_change_) on_change_(info);
}

std::optional<std::uint64_t> JobPool::submit(std::string kind, std::string actor, std::function<void()> work) {
  JobInfo info;
  {
    std::lock_guard lock(mutex_);
    if (stopping_ || queue_.size() >= queue_limit_) return std::nullopt;
    info.id = next_id_++;
    info.kind = std::move(kind);
    info.actor = std::move(actor);
    info.status = JobState::queued;
    info.created_ns = now_ns();
    jobs_[info.id] = info;
    queue_.emplace_back(info.id, std::move(work));
    // Forget the oldest finished jobs so the record stays bounded.
    while (jobs_.size() > kKeptFinishedJobs) {
      auto it = jobs_.begin();
      if (it->second.status == JobState::queued || it->second.status == JobState::running) break;
      jobs_.erase(it);
    }
  }
  cv_.notify_one();
  notify(info);
  return info.id;
}

void JobPool::report_progress(double fraction) {
  if (current_job == 0) return;
  JobInfo copy;
  {
    std::lock_guard lock(mutex_);
    auto it = jobs_.find(current_job);
    if (it == jobs_.end()) return;
    it->second.progress = fraction < 0 ? 0 : (fraction > 1 ? 1 : fraction);
    copy = it->second;
  }
  notify(copy);
}

void JobPool::worker() {
  for (;;) {
    std::pair<std::uint64_t, std::function<void()>> item;
    JobInfo copy;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;
      item = std::move(queue_.front());
      queue_.pop_front();
      auto& info = jobs_[item.first];
      info.status = JobState::running;
      copy = info;
    }
    notify(copy);
    current_job = item.first;
    std::string error;
    bool failed = false;
    try {
      item.second();
    } catch (const std::exception& e) {
      failed = true;
      error = e.what();
    } catch (...) {
      failed = true;
      error = "unknown error";
    }
    current_job = 0;
    {
      std::lock_guard lock(mutex_);
      auto& info = jobs_[item.first];
      info.status = failed ? JobState::failed : JobState::done;
      info.detail = error;
      info.progress = 1.0;
      info.finished_ns = now_ns();
      copy = info;
    }
    notify(copy);
  }
}

std::vector<JobInfo> JobPool::list() const {
  std::lock_guard lock(mutex_);
  std::vector<JobInfo> out;
  for (auto it = jobs_.rbegin(); it != jobs_.rend(); ++it) out.push_back(it->second);
  return out;
}

std::optional<JobInfo> JobPool::get(std::uint64_t id) const {
  std::lock_guard lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  return it->second;
}

void JobPool::shutdown() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  for (auto& t : threads_)
    if (t.joinable()) t.join();
  threads_.clear();
}

}  // namespace server::jobs
