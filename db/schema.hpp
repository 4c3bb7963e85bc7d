#pragma once
/// @file
/// Versioned schema. The version lives in `PRAGMA user_version`; migration n takes the database
/// from version n-1 to n and is applied, with the version bump, in one IMMEDIATE transaction, so
/// a crash leaves the database at either version, never in between.

#include "db/sqlite.hpp"

namespace db::schema {

/// Number of the newest migration.
int latest_version();
/// Version stored in the database file (0 for a new file).
int current_version(sql::Connection& c);
/// Applies migrations current+1 .. target in order. Throws db::StorageError if the file is
/// newer than `latest_version()` or a migration fails (that migration is rolled back).
/// Returns the version reached.
int migrate(sql::Connection& c, int target);

}  // namespace db::schema
