#pragma once
/// @file
/// The store's single writer thread. Producers push tasks into a bounded queue (bounded in
/// tasks and in payload bytes); the thread takes what is queued, runs each task inside one
/// IMMEDIATE transaction under its own SAVEPOINT (a failing task rolls back only itself), and
/// commits. A batch is committed when `batch_interval` has passed since its first task, when it
/// holds `max_batch_tasks`, or as soon as the queue is empty if some caller is waiting on a task
/// of the batch. Completion callbacks run after COMMIT, so "done" means "durable in the WAL".

#include "db/records.hpp"
#include "db/sqlite.hpp"

#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <future>
#include <mutex>
#include <optional>
#include <thread>
#include <type_traits>

namespace db {

class Writer {
 public:
  struct Task {
    std::function<void(sql::Connection&)> run;              ///< may throw; runs in the writer
    std::function<void()> on_commit;                        ///< after COMMIT
    std::function<void(std::exception_ptr)> on_fail;        ///< run threw or COMMIT failed
    bool waited{false};                                     ///< a caller blocks on this task
    bool is_chunk{false};
    std::size_t bytes{0};                                   ///< payload size for the bound
  };

  struct Options {
    std::size_t capacity_tasks{256};
    std::size_t capacity_bytes{256u << 20};
    std::chrono::milliseconds batch_interval{100};
    std::size_t max_batch_tasks{64};
    /// Runs on the writer thread after each committed transaction, before the tasks' callbacks,
    /// with the connection that committed it (e.g. to announce what the transaction stored).
    /// What it throws is dropped.
    std::function<void(sql::Connection&)> after_commit;
  };

  Writer(std::unique_ptr<sql::Connection> connection, Options options);
  /// Commits everything queued, then stops the thread.
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Queues a task. block=true waits for room; block=false returns false when full.
  bool push(Task task, bool block);

  /// Runs `f(connection)` in the writer and returns its result after the commit; rethrows what
  /// `f` (or the commit) threw.
  template <class F>
  auto call(F&& f) -> std::invoke_result_t<F&, sql::Connection&> {
    using R = std::invoke_result_t<F&, sql::Connection&>;
    std::promise<R> promise;
    auto future = promise.get_future();
    Task task;
    if constexpr (std::is_void_v<R>) {
      task.run = [&f](sql::Connection& c) { f(c); };
      task.on_commit = [&promise] { promise.set_value(); };
    } else {
      auto result = std::make_shared<std::optional<R>>();
      task.run = [&f, result](sql::Connection& c) { result->emplace(f(c)); };
      task.on_commit = [&promise, result] { promise.set_value(std::move(**result)); };
    }
    task.on_fail = [&promise](std::exception_ptr e) { promise.set_exception(e); };
    task.waited = true;
    push(std::move(task), /*block=*/true);
    return future.get();
  }

  /// Waits until every task queued before the call has committed.
  void flush();

  WriterStats stats() const;
  void record_async_failure(const std::string& what);

 private:
  void thread_main();
  void execute(std::vector<Task>& batch);

  std::unique_ptr<sql::Connection> connection_;
  Options options_;
  mutable std::mutex mutex_;
  std::condition_variable work_cv_;   // writer waits for tasks
  std::condition_variable space_cv_;  // producers wait for room
  std::deque<Task> queue_;
  std::size_t queued_bytes_{0};
  bool stop_{false};
  WriterStats stats_;
  std::thread thread_;
};

}  // namespace db
