#pragma once
// Test support: a SQLite database file in the temporary directory, removed with its -wal and -shm
// files before and after the test, and a one-integer query.

#include <cstdint>
#include <filesystem>
#include <string>
#include <system_error>

#include <unistd.h>

#include "common/db/sqlite.hpp"

namespace paxsense::testing {

// <tmp>/paxsense-<name>-<pid>.db
struct TempDb {
  std::filesystem::path path;
  explicit TempDb(const std::string& name)
      : path(std::filesystem::temp_directory_path() / ("paxsense-" + name + "-" + std::to_string(::getpid()) + ".db")) {
    clean();
  }
  ~TempDb() { clean(); }
  TempDb(const TempDb&) = delete;
  TempDb& operator=(const TempDb&) = delete;
  void clean() const {
    for (const char* ext : {"", "-wal", "-shm"}) std::filesystem::remove(path.string() + ext);
  }
  std::uintmax_t wal_bytes() const {  // 0 when there is no WAL file
    std::error_code ec;
    const auto n = std::filesystem::file_size(path.string() + "-wal", ec);
    return ec ? 0 : n;
  }
};

// The first column of the first row as an integer, -1 when there is no row.
inline std::int64_t query_int(db::Database& d, const std::string& sql) {
  db::Statement s(d, sql);
  return s.step() ? s.int64(0) : -1;
}

}  // namespace paxsense::testing
