#pragma once
/// @file
/// Thin RAII layer over the SQLite C API: a connection with a prepared-statement cache, and a
/// statement whose use is scoped (reset + clear bindings when the scope ends). Internal to db/.

#include <sqlite3.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>

namespace db::sql {

/// Throws db::StorageError (or db::Conflict for constraint violations) with SQLite's message.
[[noreturn]] void throw_error(sqlite3* handle, int rc, std::string_view what);

class Statement {
 public:
  Statement(sqlite3* handle, std::string_view sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  // Bind by 1-based index.
  void bind(int index, std::int64_t value);
  void bind(int index, double value);
  void bind(int index, std::string_view value);
  void bind_blob(int index, std::span<const std::byte> bytes);
  void bind_null(int index);
  void bind(int index, const std::optional<std::int64_t>& value);

  /// Steps once: true when a row is available, false when done.
  bool step();
  /// Steps a statement that must not return rows.
  void exec();
  void reset();

  std::int64_t column_int(int col) const;
  double column_double(int col) const;
  std::string column_text(int col) const;
  bool column_is_null(int col) const;
  std::optional<std::int64_t> column_optional_int(int col) const;
  std::span<const std::byte> column_blob(int col) const;

 private:
  sqlite3* handle_;
  sqlite3_stmt* stmt_{nullptr};
};

/// Resets a cached statement when the scope ends, so it can be reused and releases its read lock.
class ScopedStatement {
 public:
  explicit ScopedStatement(Statement& s) : s_(s) {}
  ~ScopedStatement() { s_.reset(); }
  ScopedStatement(const ScopedStatement&) = delete;
  ScopedStatement& operator=(const ScopedStatement&) = delete;
  Statement* operator->() { return &s_; }
  Statement& operator*() { return s_; }

 private:
  Statement& s_;
};

class Connection {
 public:
  /// Opens `path` read-write (creating it) or read-only; applies WAL, synchronous=NORMAL,
  /// foreign_keys=ON, the busy timeout and, if mmap_bytes > 0, memory-mapped I/O of that size.
  Connection(const std::string& path, bool read_only, int busy_timeout_ms,
             std::int64_t mmap_bytes = 0);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  /// Executes one or more statements without results.
  void exec(std::string_view sql);
  /// Returns a cached prepared statement for `sql` (prepared on first use), wrapped so it resets.
  ScopedStatement prepare(std::string_view sql);
  std::int64_t last_insert_rowid() const;
  int changes() const;
  sqlite3* handle() const { return handle_; }

 private:
  sqlite3* handle_{nullptr};
  std::unordered_map<std::string, std::unique_ptr<Statement>> cache_;
};

/// BEGIN (deferred or immediate) ... COMMIT, rolled back if the scope is left by an exception.
class Transaction {
 public:
  Transaction(Connection& c, bool immediate);
  ~Transaction();
  void commit();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;

 private:
  Connection& c_;
  bool open_{true};
};

}  // namespace db::sql

namespace db::sql {

/// Incremental reader of one BLOB cell (sqlite3_blob_*): reads byte ranges without loading the
/// whole value, so a range query touches only the channels and samples it needs.
class BlobReader {
 public:
  BlobReader(Connection& c, const char* table, const char* column);
  ~BlobReader();
  BlobReader(const BlobReader&) = delete;
  BlobReader& operator=(const BlobReader&) = delete;
  /// Points the reader at row `rowid`.
  void open(std::int64_t rowid);
  std::size_t size() const;
  /// Reads `out.size()` bytes starting at `offset`.
  void read(std::span<std::byte> out, std::size_t offset);

 private:
  Connection& c_;
  const char* table_;
  const char* column_;
  sqlite3_blob* blob_{nullptr};
};

}  // namespace db::sql
