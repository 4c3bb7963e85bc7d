#include "server/jobs/job_pool.hpp"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <iostream>
#include <sstream>

namespace server::jobs {

struct JobStopState {
  std::uint64_t id = 0;
  std::atomic<bool> cancelled{false};
  std::string cancelled_by;  ///< written before `cancelled` is set, read after it is seen
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
  std::chrono::milliseconds time_limit{0};
};

namespace {
thread_local std::uint64_t current_job = 0;
thread_local JobStopState* current_stop = nullptr;
std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}
constexpr std::size_t kKeptFinishedJobs = 200;

bool finished(JobState s) { return s == JobState::done || s == JobState::failed || s == JobState::cancelled; }
}  // namespace

bool set_this_thread_nice(int nice) {
  if (::setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), nice) == 0) return true;
  std::cerr << "bc-server: could not set a worker thread's nice value to " << nice << "\n";
  return false;
}

const char* to_string(JobState state) {
  switch (state) {
    case JobState::queued: return "queued";
    case JobState::running: return "running";
    case JobState::done: return "done";
    case JobState::failed: return "failed";
    case JobState::cancelling: return "cancelling";
    case JobState::cancelled: return "cancelled";
  }
  return "failed";
}

JobPool::JobPool(JobPoolOptions options, Listener on_change) : options_(options), on_change_(std::move(on_change)) {
  const int workers = options_.workers < 1 ? 1 : options_.workers;
  for (int i = 0; i < workers; ++i) threads_.emplace_back([this] { worker(); });
}

JobPool::~JobPool() { shutdown(); }

void JobPool::notify(const JobInfo& info) {
  if (on_change_ && options_.keep_records) on_change_(info);
}

std::optional<std::uint64_t> JobPool::submit(std::string kind, std::string actor, std::function<void()> work) {
  JobInfo info;
  {
    std::lock_guard lock(mutex_);
    if (stopping_ || queue_.size() >= options_.queue_limit) return std::nullopt;
    info.id = next_id_++;
    info.kind = std::move(kind);
    info.actor = std::move(actor);
    info.status = JobState::queued;
    info.created_ns = now_ns();
    auto stop = std::make_shared<JobStopState>();
    stop->id = info.id;
    stop->time_limit = options_.time_limit;
    queue_.push_back({info.id, std::move(work), stop});
    if (options_.keep_records) {
      jobs_[info.id] = info;
      stops_[info.id] = stop;
      // Forget the oldest finished jobs so the record stays bounded.
      for (auto it = jobs_.begin(); jobs_.size() > kKeptFinishedJobs && it != jobs_.end();)
        it = finished(it->second.status) ? jobs_.erase(it) : std::next(it);
    }
  }
  cv_.notify_one();
  notify(info);
  return info.id;
}

void JobPool::report_progress(double fraction) {
  if (current_job == 0 || !options_.keep_records) return;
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

std::optional<JobInfo> JobPool::cancel(std::uint64_t id, const std::string& actor) {
  JobInfo copy;
  {
    std::lock_guard lock(mutex_);
    auto it = jobs_.find(id);
    if (it == jobs_.end()) return std::nullopt;
    auto stop = stops_.find(id);
    if (stop != stops_.end() && !stop->second->cancelled.load()) {
      stop->second->cancelled_by = actor;
      stop->second->cancelled.store(true, std::memory_order_release);
      it->second.detail = "cancelled by '" + actor + "'";
      if (it->second.status == JobState::queued) it->second.status = JobState::cancelled;
      else if (it->second.status == JobState::running) it->second.status = JobState::cancelling;
    }
    copy = it->second;
  }
  notify(copy);
  return copy;
}

void JobPool::check_stop() {
  const JobStopState* s = current_stop;
  if (!s) return;
  if (s->cancelled.load(std::memory_order_acquire))
    throw JobStopped(JobStopped::Why::cancelled, "job " + std::to_string(s->id) + " was cancelled by '" + s->cancelled_by +
                                                     "' (DELETE /api/jobs/" + std::to_string(s->id) + "); nothing was stored");
  if (std::chrono::steady_clock::now() > s->deadline) {
    std::ostringstream limit;
    limit << static_cast<double>(s->time_limit.count()) / 1000.0;
    throw JobStopped(JobStopped::Why::time_limit, "job " + std::to_string(s->id) + " ran past its time limit of " +
                                                      limit.str() + " s (server.json job_time_limit_s); nothing was stored");
  }
}

bool JobPool::stop_requested() {
  const JobStopState* s = current_stop;
  return s && (s->cancelled.load(std::memory_order_acquire) || std::chrono::steady_clock::now() > s->deadline);
}

void JobPool::worker() {
  if (options_.nice > 0) set_this_thread_nice(options_.nice);
  for (;;) {
    Queued item;
    JobInfo copy;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;
      item = std::move(queue_.front());
      queue_.pop_front();
      if (options_.keep_records) {
        auto& info = jobs_[item.id];
        if (info.status == JobState::queued) info.status = JobState::running;
        copy = info;
      }
    }
    if (options_.keep_records) notify(copy);
    if (item.stop->time_limit.count() > 0) item.stop->deadline = std::chrono::steady_clock::now() + item.stop->time_limit;
    current_job = item.id;
    current_stop = item.stop.get();
    std::string error;
    JobState outcome = JobState::done;
    try {
      item.work();
    } catch (const JobStopped& e) {
      outcome = e.why() == JobStopped::Why::cancelled ? JobState::cancelled : JobState::failed;
      error = e.what();
    } catch (const std::exception& e) {
      outcome = JobState::failed;
      error = e.what();
    } catch (...) {
      outcome = JobState::failed;
      error = "unknown error";
    }
    current_job = 0;
    current_stop = nullptr;
    if (!options_.keep_records) continue;
    {
      std::lock_guard lock(mutex_);
      stops_.erase(item.id);
      auto& info = jobs_[item.id];
      info.status = outcome;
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
