#include "db/writer.hpp"

#include "db/errors.hpp"

namespace db {

Writer::Writer(std::unique_ptr<sql::Connection> connection, Options options)
    : connection_(std::move(connection)), options_(options) {
  if (options_.capacity_tasks == 0) throw InvalidArgument("queue_capacity_tasks must be > 0");
  if (options_.max_batch_tasks == 0) throw InvalidArgument("max_batch_tasks must be > 0");
  thread_ = std::thread([this] { thread_main(); });
}

Writer::~Writer() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  work_cv_.notify_all();
  space_cv_.notify_all();
  thread_.join();
}

bool Writer::push(Task task, bool block) {
  std::unique_lock lock(mutex_);
  const auto full = [&] {
    // A task larger than the byte bound still goes through once the queue is empty.
    return queue_.size() >= options_.capacity_tasks ||
           (!queue_.empty() && queued_bytes_ + task.bytes > options_.capacity_bytes);
  };
  if (stop_) throw StorageError("store is closing; write refused");
  if (full()) {
    if (!block) return false;
    space_cv_.wait(lock, [&] { return !full() || stop_; });
    if (stop_) throw StorageError("store is closing; write refused");
  }
  queued_bytes_ += task.bytes;
  queue_.push_back(std::move(task));
  stats_.queue_depth = queue_.size();
  lock.unlock();
  work_cv_.notify_one();
  return true;
}

void Writer::flush() {
  call([](sql::Connection&) {});
}

WriterStats Writer::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

void Writer::record_async_failure(const std::string& what) {
  std::lock_guard lock(mutex_);
  ++stats_.async_failures;
  stats_.last_async_error = what;
  stats_.last_async_error_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

void Writer::thread_main() {
  std::vector<Task> batch;
  batch.reserve(options_.max_batch_tasks);
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      work_cv_.wait(lock, [&] { return !queue_.empty() || stop_; });
      if (queue_.empty() && stop_) return;
      const auto deadline = std::chrono::steady_clock::now() + options_.batch_interval;
      bool waited = false;
      for (;;) {
        while (!queue_.empty() && batch.size() < options_.max_batch_tasks) {
          waited = waited || queue_.front().waited;
          queued_bytes_ -= queue_.front().bytes;
          batch.push_back(std::move(queue_.front()));
          queue_.pop_front();
        }
        stats_.queue_depth = queue_.size();
        space_cv_.notify_all();
        if (batch.size() >= options_.max_batch_tasks || waited || stop_) break;
        if (!work_cv_.wait_until(lock, deadline, [&] { return !queue_.empty() || stop_; })) break;
      }
    }
    execute(batch);
    batch.clear();
  }
}

void Writer::execute(std::vector<Task>& batch) {
  // 0: not run (BEGIN failed), 1: ran and succeeded, 2: failed and already told.
  std::vector<char> ok(batch.size(), 0);
  std::exception_ptr commit_error;
  try {
    sql::Transaction tx(*connection_, /*immediate=*/true);
    for (std::size_t i = 0; i < batch.size(); ++i) {
      connection_->exec("SAVEPOINT task");
      try {
        batch[i].run(*connection_);
        connection_->exec("RELEASE task");
        ok[i] = 1;
      } catch (...) {
        // Tell the caller first: should the rollback itself fail, the whole batch is rolled
        // back below and this task must not be reported twice.
        const std::exception_ptr task_error = std::current_exception();
        ok[i] = 2;
        if (batch[i].on_fail) batch[i].on_fail(task_error);
        try {
          connection_->exec("ROLLBACK TO task");
          connection_->exec("RELEASE task");
        } catch (...) {
          // SQLite rolled the whole transaction back by itself (a full database or disk, an I/O
          // error): the savepoint is gone. The rest of the batch fails with the cause, not with
          // the clean-up's "no such savepoint".
          std::rethrow_exception(task_error);
        }
      }
    }
    tx.commit();
  } catch (...) {
    commit_error = std::current_exception();
  }
  if (!commit_error && options_.after_commit) {
    try {
      options_.after_commit(*connection_);
    } catch (...) {
      // Announcing is best effort: what was stored stays stored and every caller hears success.
    }
  }
  // Stats first, callbacks second: a caller woken by its callback sees counters that include
  // its own write.
  {
    std::uint64_t committed = 0;
    std::uint64_t chunks = 0;
    for (std::size_t i = 0; i < batch.size() && !commit_error; ++i) {
      if (ok[i] != 1) continue;
      ++committed;
      if (batch[i].is_chunk) ++chunks;
    }
    std::lock_guard lock(mutex_);
    stats_.tasks_committed += committed;
    stats_.chunks_committed += chunks;
    if (!commit_error) ++stats_.transactions;
  }
  for (std::size_t i = 0; i < batch.size(); ++i) {
    if (ok[i] == 2) continue;
    if (commit_error) {
      // BEGIN or COMMIT failed: nothing of this batch is stored; every caller hears why.
      if (batch[i].on_fail) batch[i].on_fail(commit_error);
    } else if (ok[i] == 1 && batch[i].on_commit) {
      batch[i].on_commit();
    }
  }
}

}  // namespace db
