#pragma once
// Schema migrations: migrations/NNNN_*.sql, compiled into the binary, applied in order at start.
//
// PRAGMA user_version holds the number of the last migration applied. apply_migrations() runs
// every newer migration, each with its user_version bump, in one transaction; a failure rolls
// back everything and throws. A database whose user_version is newer than this binary knows
// is refused (std::runtime_error) rather than touched.

#include "common/db/sqlite.hpp"

namespace paxsense::server {

// Highest migration number compiled in.
int latest_schema_version();
// Returns the schema version after migrating.
int apply_migrations(db::Database& db);

}  // namespace paxsense::server
