#pragma once
/// @file
/// Typed errors thrown by the store. The server maps them onto HTTP problems in one place:
///   db::InvalidArgument -> 400/422 (bad value; message names the field and the value)
///   db::NotFound        -> 404     (unknown id)
///   db::Conflict        -> 409     (immutable record in use, wrong run status, duplicate name)
///   db::StorageError    -> 500/503 (SQLite failed: disk full, corrupt file, I/O error)
///   db::StorageFull     -> 507     (samples do not fit the storage budget even after eviction)
/// A call that throws has written nothing.

#include <stdexcept>
#include <string>

namespace db {

/// A caller-supplied value is malformed or out of range. Message names the field and the value.
class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// The id (model, gain set, run, token) does not exist.
class NotFound : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The request is well-formed but conflicts with stored state (record in use and therefore
/// immutable, run not open for recording, duplicate unique name).
class Conflict : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// SQLite reported an error that is not the caller's fault (I/O, full disk, corruption, busy).
class StorageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Samples do not fit within the storage budget (or above the free-space floor) even after every
/// evictable run's samples were evicted: the run's recording has ended. The message says what
/// holds the space (pinned runs, the run itself) and what to do.
class StorageFull : public StorageError {
 public:
  using StorageError::StorageError;
};

}  // namespace db
