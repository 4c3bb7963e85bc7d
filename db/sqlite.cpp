#include "db/sqlite.hpp"

#include "db/errors.hpp"

#include <string>

namespace db::sql {

void throw_error(sqlite3* handle, int rc, std::string_view what) {
  std::string msg{what};
  msg += ": ";
  msg += handle != nullptr ? sqlite3_errmsg(handle) : sqlite3_errstr(rc);
  if ((rc & 0xff) == SQLITE_CONSTRAINT) throw Conflict(msg);
  throw StorageError(msg);
}

Statement::Statement(sqlite3* handle, std::string_view sql) : handle_(handle) {
  const int rc = sqlite3_prepare_v3(handle_, sql.data(), static_cast<int>(sql.size()),
                                    SQLITE_PREPARE_PERSISTENT, &stmt_, nullptr);
  if (rc != SQLITE_OK) throw_error(handle_, rc, "prepare '" + std::string(sql) + "'");
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

void Statement::bind(int index, std::int64_t value) {
  const int rc = sqlite3_bind_int64(stmt_, index, value);
  if (rc != SQLITE_OK) throw_error(handle_, rc, "bind");
}
void Statement::bind(int index, double value) {
  const int rc = sqlite3_bind_double(stmt_, index, value);
  if (rc != SQLITE_OK) throw_error(handle_, rc, "bind");
}
void Statement::bind(int index, std::string_view value) {
  const int rc = sqlite3_bind_text64(stmt_, index, value.data(), value.size(), SQLITE_TRANSIENT,
                                     SQLITE_UTF8);
  if (rc != SQLITE_OK) throw_error(handle_, rc, "bind");
}
void Statement::bind_blob(int index, std::span<const std::byte> bytes) {
  // SQLITE_STATIC: callers keep the bytes alive until the statement has been stepped.
  const int rc = sqlite3_bind_blob64(stmt_, index, bytes.data(), bytes.size(), SQLITE_STATIC);
  if (rc != SQLITE_OK) throw_error(handle_, rc, "bind");
}
void Statement::bind_null(int index) {
  const int rc = sqlite3_bind_null(stmt_, index);
  if (rc != SQLITE_OK) throw_error(handle_, rc, "bind");
}
void Statement::bind(int index, const std::optional<std::int64_t>& value) {
  if (value) {
    bind(index, *value);
  } else {
    bind_null(index);
  }
}

bool Statement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  throw_error(handle_, rc, std::string("step '") + sqlite3_sql(stmt_) + "'");
}

void Statement::exec() {
  while (step()) {
  }
}

void Statement::reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

std::int64_t Statement::column_int(int col) const { return sqlite3_column_int64(stmt_, col); }
double Statement::column_double(int col) const { return sqlite3_column_double(stmt_, col); }
std::string Statement::column_text(int col) const {
  const auto* p = sqlite3_column_text(stmt_, col);
  const int n = sqlite3_column_bytes(stmt_, col);
  return p == nullptr ? std::string{} : std::string(reinterpret_cast<const char*>(p),
                                                    static_cast<std::size_t>(n));
}
bool Statement::column_is_null(int col) const {
  return sqlite3_column_type(stmt_, col) == SQLITE_NULL;
}
std::optional<std::int64_t> Statement::column_optional_int(int col) const {
  if (column_is_null(col)) return std::nullopt;
  return column_int(col);
}
std::span<const std::byte> Statement::column_blob(int col) const {
  const void* p = sqlite3_column_blob(stmt_, col);
  const int n = sqlite3_column_bytes(stmt_, col);
  if (p == nullptr) return {};
  return {static_cast<const std::byte*>(p), static_cast<std::size_t>(n)};
}

Connection::Connection(const std::string& path, bool read_only, int busy_timeout_ms,
                       std::int64_t mmap_bytes) {
  // Read connections open read-write but set query_only: a READONLY handle cannot recover a
  // hot WAL index, and query_only still refuses every write.
  const int flags = SQLITE_OPEN_READWRITE | (read_only ? 0 : SQLITE_OPEN_CREATE) |
                    SQLITE_OPEN_NOMUTEX;
  const int rc = sqlite3_open_v2(path.c_str(), &handle_, flags, nullptr);
  if (rc != SQLITE_OK) {
    std::string msg = "cannot open database '" + path + "': " +
                      (handle_ != nullptr ? sqlite3_errmsg(handle_) : sqlite3_errstr(rc));
    sqlite3_close_v2(handle_);
    handle_ = nullptr;
    throw StorageError(msg);
  }
  sqlite3_extended_result_codes(handle_, 1);
  sqlite3_busy_timeout(handle_, busy_timeout_ms);
  try {
    if (!read_only) exec("PRAGMA journal_mode=WAL");
    exec("PRAGMA synchronous=NORMAL; PRAGMA foreign_keys=ON;");
    if (read_only) exec("PRAGMA query_only=ON");
    // Memory-mapped reads: a range query's BLOB pages are copied from the map instead of one
    // read() per page (measured 3-10x faster for short windows; docs/storage.md).
    if (mmap_bytes > 0) exec("PRAGMA mmap_size=" + std::to_string(mmap_bytes));
  } catch (...) {
    sqlite3_close_v2(handle_);
    handle_ = nullptr;
    throw;
  }
}

Connection::~Connection() {
  cache_.clear();  // finalize statements before closing
  sqlite3_close_v2(handle_);
}

void Connection::exec(std::string_view sql) {
  std::string s{sql};
  char* err = nullptr;
  const int rc = sqlite3_exec(handle_, s.c_str(), nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    std::string msg = err != nullptr ? err : sqlite3_errstr(rc);
    sqlite3_free(err);
    if ((rc & 0xff) == SQLITE_CONSTRAINT) throw Conflict(msg);
    throw StorageError("'" + s.substr(0, 80) + "': " + msg);
  }
}

ScopedStatement Connection::prepare(std::string_view sql) {
  std::string key{sql};
  auto it = cache_.find(key);
  if (it == cache_.end()) {
    it = cache_.emplace(key, std::make_unique<Statement>(handle_, sql)).first;
  }
  return ScopedStatement(*it->second);
}

std::int64_t Connection::last_insert_rowid() const { return sqlite3_last_insert_rowid(handle_); }
int Connection::changes() const { return sqlite3_changes(handle_); }

Transaction::Transaction(Connection& c, bool immediate) : c_(c) {
  c_.exec(immediate ? "BEGIN IMMEDIATE" : "BEGIN");
}
Transaction::~Transaction() {
  if (open_) {
    try {
      c_.exec("ROLLBACK");
    } catch (...) {  // NOLINT(bugprone-empty-catch): nothing more to do while unwinding
    }
  }
}
void Transaction::commit() {
  c_.exec("COMMIT");
  open_ = false;
}

}  // namespace db::sql

namespace db::sql {

BlobReader::BlobReader(Connection& c, const char* table, const char* column)
    : c_(c), table_(table), column_(column) {}

BlobReader::~BlobReader() {
  if (blob_ != nullptr) sqlite3_blob_close(blob_);
}

void BlobReader::open(std::int64_t rowid) {
  int rc = SQLITE_OK;
  if (blob_ == nullptr) {
    rc = sqlite3_blob_open(c_.handle(), "main", table_, column_, rowid, 0, &blob_);
  } else {
    rc = sqlite3_blob_reopen(blob_, rowid);
  }
  if (rc != SQLITE_OK) {
    if (blob_ != nullptr) {
      sqlite3_blob_close(blob_);
      blob_ = nullptr;
    }
    throw_error(c_.handle(), rc, std::string("open blob ") + table_ + "." + column_ + " row " +
                                     std::to_string(rowid));
  }
}

std::size_t BlobReader::size() const {
  return blob_ == nullptr ? 0u : static_cast<std::size_t>(sqlite3_blob_bytes(blob_));
}

void BlobReader::read(std::span<std::byte> out, std::size_t offset) {
  if (out.empty()) return;
  const int rc = sqlite3_blob_read(blob_, out.data(), static_cast<int>(out.size()),
                                   static_cast<int>(offset));
  if (rc != SQLITE_OK) throw_error(c_.handle(), rc, "read blob");
}

}  // namespace db::sql
