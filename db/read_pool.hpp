#pragma once
/// @file
/// A small pool of read connections (query_only). WAL lets each read run on its own snapshot
/// while the writer commits. A lease returns its connection to the pool when destroyed.

#include "db/sqlite.hpp"

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace db {

class ReadPool {
 public:
  ReadPool(std::string path, int max_connections, int busy_timeout_ms, std::int64_t mmap_bytes);

  class Lease {
   public:
    Lease(ReadPool& pool, std::unique_ptr<sql::Connection> c) : pool_(pool), c_(std::move(c)) {}
    ~Lease() { pool_.give_back(std::move(c_)); }
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    sql::Connection& operator*() { return *c_; }
    sql::Connection* operator->() { return c_.get(); }

   private:
    ReadPool& pool_;
    std::unique_ptr<sql::Connection> c_;
  };

  /// Borrows a connection, opening one if fewer than max exist, else waiting for one.
  Lease acquire();

 private:
  void give_back(std::unique_ptr<sql::Connection> c);

  std::string path_;
  int max_connections_;
  int busy_timeout_ms_;
  std::int64_t mmap_bytes_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<std::unique_ptr<sql::Connection>> idle_;
  int open_{0};
};

/// A read transaction: one consistent snapshot for several statements.
class ReadSnapshot {
 public:
  explicit ReadSnapshot(sql::Connection& c) : c_(c) { c_.exec("BEGIN"); }
  ~ReadSnapshot() {
    try {
      c_.exec("COMMIT");
    } catch (...) {  // a read transaction has nothing to lose
    }
  }
  ReadSnapshot(const ReadSnapshot&) = delete;
  ReadSnapshot& operator=(const ReadSnapshot&) = delete;

 private:
  sql::Connection& c_;
};

}  // namespace db
