#pragma once
/// @file
/// Runs long work off the I/O threads on a small pool of worker threads with a bounded queue. Two
/// pools run in the server: the jobs (designs, simulations: one worker, each job recorded with its
/// status and progress for GET /api/jobs and the stream's job messages, cancellable, with a time
/// limit) and the heavy reads (sample ranges, exports, long lists: unrecorded, on threads of lower
/// CPU priority so the I/O threads that carry trips and rig commands keep the CPU they need).
///
/// Cancellation and the time limit are cooperative: the work calls check_stop() (or polls
/// stop_requested()) between steps; the pool never kills a thread.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace server::jobs {

enum class JobState : std::uint8_t { queued, running, done, failed, cancelling, cancelled };
/// "queued" | "running" | "done" | "failed" | "cancelling" | "cancelled" (GET /api/jobs, the `job`
/// stream message). `cancelling`: running, asked to stop; it ends `cancelled` at its next check.
const char* to_string(JobState state);

/// Thrown by JobPool::check_stop() inside a job that was cancelled or ran past its time limit.
class JobStopped : public std::runtime_error {
 public:
  enum class Why { cancelled, time_limit };
  JobStopped(Why why, const std::string& message) : std::runtime_error(message), why_(why) {}
  Why why() const noexcept { return why_; }

 private:
  Why why_;
};

/// Sets the calling thread's nice value (Linux: per thread); false (and a line on stderr) if refused.
bool set_this_thread_nice(int nice);

/// A job's stop request and deadline, shared by the pool and the thread running it (job_pool.cpp).
struct JobStopState;

struct JobPoolOptions {
  int workers = 1;                       ///< threads (≥ 1)
  std::size_t queue_limit = 16;          ///< jobs waiting before submit refuses
  bool keep_records = true;              ///< list/get/cancel and the listener see the jobs
  std::chrono::milliseconds time_limit{0};  ///< per job, from its start (0: none)
  int nice = 0;                          ///< the workers' nice value (0: as the process; > 0: lower priority)
};

struct JobInfo {
  std::uint64_t id = 0;
  std::string kind;      ///< e.g. "POST /api/designs"
  std::string actor;     ///< token name
  JobState status = JobState::queued;
  double progress = 0.0; ///< 0..1
  std::string detail;    ///< failure reason (also why it was cancelled or stopped)
  std::int64_t created_ns = 0;
  std::int64_t finished_ns = 0;
};

class JobPool {
 public:
  using Listener = std::function<void(const JobInfo&)>;
  explicit JobPool(JobPoolOptions options, Listener on_change = {});
  ~JobPool();
  JobPool(const JobPool&) = delete;
  JobPool& operator=(const JobPool&) = delete;

  /// Queues `work`; returns the job id, or std::nullopt when the queue is full (caller answers 503).
  /// `work` returns normally for "done"; an exception marks the job "failed" with its message
  /// (the work itself is responsible for answering its HTTP request in both cases).
  std::optional<std::uint64_t> submit(std::string kind, std::string actor, std::function<void()> work);
  /// Sets progress of the job running on this thread (0..1); no-op outside a job.
  void report_progress(double fraction);
  /// Asks a job to stop: a queued one is answered at once by its work's first check_stop(), a
  /// running one at its next. Returns its record afterwards (nullopt: unknown id or not recorded).
  std::optional<JobInfo> cancel(std::uint64_t id, const std::string& actor);
  /// Inside a job: throws JobStopped when it was cancelled or is past its time limit; no-op outside
  /// a job. Cheap (an atomic load and a clock read).
  static void check_stop();
  /// Inside a job: whether check_stop() would throw (for loops that must stop without throwing).
  static bool stop_requested();
  const JobPoolOptions& options() const { return options_; }

  std::vector<JobInfo> list() const;
  std::optional<JobInfo> get(std::uint64_t id) const;
  /// Stops accepting, finishes queued jobs, joins the workers.
  void shutdown();

 private:
  struct Queued {
    std::uint64_t id;
    std::function<void()> work;
    std::shared_ptr<JobStopState> stop;
  };
  void worker();
  void notify(const JobInfo& info);

  JobPoolOptions options_;
  Listener on_change_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Queued> queue_;
  std::map<std::uint64_t, JobInfo> jobs_;
  std::map<std::uint64_t, std::shared_ptr<JobStopState>> stops_;  ///< queued and running jobs
  std::uint64_t next_id_ = 1;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace server::jobs
