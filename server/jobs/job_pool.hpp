#pragma once
/// @file
/// Runs long work (design, simulation, export, identification) off the I/O threads on a small pool
/// of worker threads with a bounded queue, and keeps a record of each job (status, progress) for
/// GET /api/jobs and the stream's job messages.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace server::jobs {

enum class JobState : std::uint8_t { queued, running, done, failed };
/// "queued" | "running" | "done" | "failed" (GET /api/jobs, the `job` stream message).
const char* to_string(JobState state);

struct JobInfo {
  std::uint64_t id = 0;
  std::string kind;      ///< e.g. "POST /api/designs"
  std::string actor;     ///< token name
  JobState status = JobState::queued;
  double progress = 0.0; ///< 0..1
  std::string detail;    ///< failure reason
  std::int64_t created_ns = 0;
  std::int64_t finished_ns = 0;
};

class JobPool {
 public:
  using Listener = std::function<void(const JobInfo&)>;
  /// @param workers threads (≥ 1); @param queue_limit jobs waiting before submit refuses
  JobPool(int workers, std::size_t queue_limit, Listener on_change = {});
  ~JobPool();
  JobPool(const JobPool&) = delete;
  JobPool& operator=(const JobPool&) = delete;

  /// Queues `work`; returns the job id, or std::nullopt when the queue is full (caller answers 503).
  /// `work` returns normally for "done"; an exception marks the job "failed" with its message
  /// (the work itself is responsible for answering its HTTP request in both cases).
  std::optional<std::uint64_t> submit(std::string kind, std::string actor, std::function<void()> work);
  /// Sets progress of the job running on this thread (0..1); no-op outside a job.
  void report_progress(double fraction);

  std::vector<JobInfo> list() const;
  std::optional<JobInfo> get(std::uint64_t id) const;
  /// Stops accepting, finishes queued jobs, joins the workers.
  void shutdown();

 private:
  void worker();
  void notify(const JobInfo& info);

  Listener on_change_;
  std::size_t queue_limit_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::pair<std::uint64_t, std::function<void()>>> queue_;
  std::map<std::uint64_t, JobInfo> jobs_;
  std::uint64_t next_id_ = 1;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace server::jobs
