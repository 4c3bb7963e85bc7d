#include "db/errors.hpp"
#include "db/sqlite.hpp"
#include "db/store.hpp"
#include "db/writer.hpp"
#include "temp_db.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace {

db::RunStart one_channel_run() {
  db::RunStart s;
  s.kind = "recording";
  s.channels = {{"x_D", "m"}};
  s.sample_rate_hz = 20000.0;
  return s;
}

db::ChunkInput chunk(std::int64_t index, std::int64_t count = 100) {
  db::ChunkInput c;
  c.first_sample = index * count;
  c.t0_ns = index * count * 50000;
  c.count = count;
  c.data.assign(static_cast<std::size_t>(count), static_cast<float>(index));
  return c;
}

TEST(Writer, BatchesQueuedWritesIntoFewTransactions) {
  db_test::TempDb tmp;
  db::StoreOptions o;
  o.batch_interval_ms = 200;
  o.max_batch_tasks = 1000;
  o.queue_capacity_tasks = 1000;
  db::Store store(tmp.path(), o);
  const auto run = store.begin_run(one_channel_run());
  const auto before = store.writer_stats().transactions;
  for (int i = 0; i < 100; ++i) store.append_chunk(run.id, chunk(i));
  store.flush();
  const auto stats = store.writer_stats();
  EXPECT_EQ(stats.chunks_committed, 100u);
  EXPECT_LE(stats.transactions - before, 10u) << "100 chunks should share a few transactions";
  EXPECT_EQ(store.get_run(run.id).chunk_count, 100);  // flush is a barrier: all visible now
}

TEST(Writer, FullQueueRefusesTryAppendWithoutLosingAcceptedChunks) {
  db_test::TempDb tmp;
  db::StoreOptions o;
  o.queue_capacity_tasks = 2;
  o.max_batch_tasks = 1;
  o.busy_timeout_ms = 10000;
  db::Store store(tmp.path(), o);
  const auto run = store.begin_run(one_channel_run());
  // Another connection holds the write lock: the writer stalls on its next BEGIN IMMEDIATE.
  db::sql::Connection blocker(tmp.path().string(), false, 1000);
  blocker.exec("BEGIN IMMEDIATE");
  int accepted = 0;
  bool refused = false;
  for (int i = 0; i < 10 && !refused; ++i) {
    if (store.try_append_chunk(run.id, chunk(i))) {
      ++accepted;
    } else {
      refused = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(refused);
  EXPECT_GE(accepted, 2);
  EXPECT_LE(accepted, 3);  // one in the stalled writer, two in the queue
  blocker.exec("COMMIT");
  store.flush();
  EXPECT_EQ(store.get_run(run.id).chunk_count, accepted);
  // The refused chunk's index is still free: the recorder can retry it.
  EXPECT_TRUE(store.try_append_chunk(run.id, chunk(accepted)));
  store.flush();
  EXPECT_EQ(store.get_run(run.id).chunk_count, accepted + 1);
}

TEST(Writer, FailingWriteRollsBackOnlyItself) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const auto run = store.begin_run(one_channel_run());
  for (int i = 0; i < 5; ++i) store.append_chunk(run.id, chunk(i));
  db::EventInput e;
  e.kind = "command";
  e.actor = "alice";
  e.run_id = 9999;  // fails inside the writer, in the same batch as the chunks
  EXPECT_THROW(store.log_event(e), db::InvalidArgument);
  for (int i = 5; i < 10; ++i) store.append_chunk(run.id, chunk(i));
  store.flush();
  EXPECT_EQ(store.get_run(run.id).chunk_count, 10);
  EXPECT_TRUE(store.list_events({}).events.empty());
}

TEST(Writer, LockedDatabaseFailsCallersInsteadOfHangingThem) {
  db_test::TempDb tmp;
  db::StoreOptions o;
  o.busy_timeout_ms = 50;
  db::Store store(tmp.path(), o);
  const auto run = store.begin_run(one_channel_run());
  db::sql::Connection blocker(tmp.path().string(), false, 1000);
  blocker.exec("BEGIN IMMEDIATE");  // the writer's BEGIN IMMEDIATE times out
  db::EventInput e;
  e.kind = "command";
  e.actor = "alice";
  EXPECT_THROW(store.log_event(e), db::StorageError);
  store.append_chunk(run.id, chunk(0));  // queued; its batch fails too
  EXPECT_THROW(store.flush(), db::StorageError);
  EXPECT_GE(store.writer_stats().async_failures, 1u);
  EXPECT_NE(store.writer_stats().last_async_error.find("sample 0"), std::string::npos)
      << store.writer_stats().last_async_error;
  blocker.exec("COMMIT");
  // The store works again once the lock is gone; nothing of the failed batches was stored.
  store.log_event(e);
  EXPECT_EQ(store.list_events({}).events.size(), 1u);
  EXPECT_EQ(store.get_run(run.id).chunk_count, 0);
}

TEST(Writer, ReadersRunConcurrentlyWithTheWriter) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const auto run = store.begin_run(one_channel_run());
  std::atomic<bool> done{false};
  std::atomic<int> reads{0};
  std::atomic<int> errors{0};
  std::thread reader([&] {
    std::int64_t last = 0;
    while (!done) {
      try {
        db::SampleQuery q;
        q.max_points = 100;
        const auto r = store.read_samples(run.id, q);
        if (r.samples_in_range < last) ++errors;  // snapshots never go backwards
        last = r.samples_in_range;
        ++reads;
      } catch (...) {
        ++errors;
      }
    }
  });
  // Interleave for real: the reader must complete reads between the writer's batches, not only
  // before or after them (on a loaded machine the writer can otherwise finish before the reader
  // thread is scheduled at all). Waits are bounded.
  const auto wait_for_reads_beyond = [&](int n) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (reads.load() <= n && std::chrono::steady_clock::now() < until) std::this_thread::yield();
  };
  int reads_during_writes = 0;
  for (int i = 0; i < 200; ++i) {
    store.append_chunk(run.id, chunk(i));
    if (i % 50 == 0) {
      store.flush();
      const int before = reads.load();
      wait_for_reads_beyond(before);
      reads_during_writes += reads.load() > before ? 1 : 0;
    }
  }
  store.flush();
  done = true;
  reader.join();
  EXPECT_EQ(errors, 0);
  EXPECT_EQ(reads_during_writes, 4);
  EXPECT_EQ(store.get_run(run.id).sample_count, 200 * 100);
}

TEST(Writer, ClosingTheStoreCommitsWhatWasQueued) {
  db_test::TempDb tmp;
  std::int64_t id = 0;
  {
    db::StoreOptions o;
    o.batch_interval_ms = 5000;  // nothing would commit on its own before the destructor
    db::Store store(tmp.path(), o);
    id = store.begin_run(one_channel_run()).id;
    for (int i = 0; i < 20; ++i) store.append_chunk(id, chunk(i));
  }
  db::Store store(tmp.path());
  EXPECT_EQ(store.get_run(id).chunk_count, 20);
}

}  // namespace

// A full database (disk full, quota, max_page_count) fails the write that needs a new page. SQLite
// may then roll back the whole transaction by itself, so the batch's savepoint is gone: every task
// of the batch must hear the cause ("database or disk is full"), not the failed clean-up
// ("no such savepoint"), and the writer must go on once there is room again.
TEST(Writer, FullDatabaseTellsEveryTaskOfTheBatchTheCause) {
  db_test::TempDb tmp;
  auto connection = std::make_unique<db::sql::Connection>(tmp.path().string(), false, 1000);
  connection->exec("CREATE TABLE blobs(x BLOB)");
  db::Writer::Options o;
  o.batch_interval = std::chrono::milliseconds(300);
  o.max_batch_tasks = 64;
  db::Writer writer(std::move(connection), o);
  writer.call([](db::sql::Connection& c) { c.exec("PRAGMA max_page_count = 24"); });  // ~96 KiB in all

  std::mutex m;
  std::vector<std::string> failures;
  std::atomic<int> finished{0};
  auto insert = [&](int bytes) {
    db::Writer::Task t;
    t.run = [bytes](db::sql::Connection& c) {
      c.exec("INSERT INTO blobs VALUES (zeroblob(" + std::to_string(bytes) + "))");
    };
    t.on_commit = [&] { ++finished; };
    t.on_fail = [&](std::exception_ptr e) {
      try {
        std::rethrow_exception(e);
      } catch (const std::exception& ex) {
        std::lock_guard lock(m);
        failures.push_back(ex.what());
      }
      ++finished;
    };
    writer.push(std::move(t), true);
  };
  // One batch: a small write, one too big for the file, two more small ones.
  insert(1000);
  insert(400'000);
  insert(1000);
  insert(1000);
  for (int i = 0; i < 500 && finished < 4; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_EQ(finished.load(), 4);
  ASSERT_FALSE(failures.empty());
  for (const auto& f : failures) {
    EXPECT_NE(f.find("full"), std::string::npos) << f;
    EXPECT_EQ(f.find("savepoint"), std::string::npos) << f;
  }
  // Room again: the writer still works.
  writer.call([](db::sql::Connection& c) { c.exec("PRAGMA max_page_count = 100000"); });
  EXPECT_NO_THROW(writer.call([](db::sql::Connection& c) { c.exec("INSERT INTO blobs VALUES (zeroblob(10))"); }));
}
