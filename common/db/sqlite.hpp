#pragma once
// Thin RAII wrapper over the SQLite C API, shared by the server's store and the agent's spool.
//
// Database owns one connection; Statement one prepared statement (bind by 1-based index, step,
// read columns by 0-based index). Transaction rolls back unless commit() was called.
// Errors: every failing call throws SqliteError carrying SQLite's extended result code and
// message. A Database is used from one thread at a time (the caller serialises); SQLite is
// built thread-safe on Debian, so separate connections may live on separate threads.
// <sqlite3.h> is not included here.

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <string_view>
#include <vector>

struct sqlite3;
struct sqlite3_stmt;

namespace paxsense::db {

class SqliteError : public std::runtime_error {
 public:
  SqliteError(int code, const std::string& what) : std::runtime_error(what), code_(code) {}
  int code() const { return code_; }  // extended result code
  bool is_constraint() const { return (code_ & 0xff) == 19; }  // SQLITE_CONSTRAINT
  bool is_full() const { return (code_ & 0xff) == 13; }        // SQLITE_FULL
  bool is_busy() const { return (code_ & 0xff) == 5 || (code_ & 0xff) == 6; }  // SQLITE_BUSY, SQLITE_LOCKED

 private:
  int code_;
};

struct OpenOptions {
  bool read_only = false;
  bool create = true;
  int busy_timeout_ms = 5000;
  bool wal = true;                 // journal_mode=WAL (ignored for :memory:)
  const char* synchronous = "NORMAL";  // NORMAL or FULL
  // A commit's WAL frames written with one call (common/db/wal_gather_vfs.hpp); needs FULL.
  bool gather_wal_writes = false;
};

class Database {
 public:
  explicit Database(const std::string& path, const OpenOptions& opt = {});
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  void exec(const std::string& sql);  // one or more statements, no results
  void run(const std::string& sql);   // one statement, no results, prepared once (the cache below)
  std::int64_t last_insert_rowid() const;
  int changes() const;
  sqlite3* handle() const { return db_; }
  const std::string& path() const { return path_; }
  int busy_timeout_ms() const { return busy_timeout_ms_; }  // as opened

 private:
  friend class Statement;
  // Prepared statements are kept per connection by their SQL text and reused: preparing costs
  // tens of microseconds, a fifth of an ingest request's database time. A connection is used by
  // one thread at a time (the writer under the store's lock, readers leased from a pool), so the
  // cache needs no lock. At most kMaxCached statements are kept.
  static constexpr std::size_t kMaxCached = 128;
  sqlite3_stmt* take_prepared(const std::string& sql);
  void give_back(std::string&& sql, sqlite3_stmt* st);
  sqlite3* db_ = nullptr;
  std::string path_;
  int busy_timeout_ms_ = 0;
  std::unordered_map<std::string, std::vector<sqlite3_stmt*>> cache_;
  std::size_t cached_ = 0;
};

class Statement {
 public:
  Statement(Database& db, const std::string& sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int i, std::int64_t v);
  Statement& bind(int i, int v) { return bind(i, static_cast<std::int64_t>(v)); }
  Statement& bind(int i, double v);
  Statement& bind(int i, std::string_view text);
  Statement& bind(int i, const char* text) { return bind(i, std::string_view(text)); }
  Statement& bind(int i, const std::string& text) { return bind(i, std::string_view(text)); }
  Statement& bind_blob(int i, const void* data, std::size_t n);
  // Bound without a copy: the bytes must stay in place and unchanged until the statement has
  // been stepped and reset (or destroyed). For the hot insert paths, whose values outlive the
  // statement's use; bind() copies (SQLite's build here has no lookaside: each copy is a malloc).
  Statement& bind_static(int i, std::string_view text);
  Statement& bind_blob_static(int i, const void* data, std::size_t n);
  Statement& bind_null(int i);
  // Steps once: true when a row is available, false when done.
  bool step();
  // Steps to completion (for INSERT/UPDATE/DELETE).
  void run() {
    while (step()) {
    }
  }
  void reset();  // ready to step again, bindings cleared

  bool is_null(int col) const;
  std::int64_t int64(int col) const;
  double real(int col) const;
  std::string text(int col) const;
  std::vector<std::uint8_t> blob(int col) const;
  std::optional<std::string> opt_text(int col) const {
    return is_null(col) ? std::nullopt : std::optional<std::string>(text(col));
  }

 private:
  Database& db_;
  std::string sql_;
  sqlite3_stmt* st_ = nullptr;
};

class Transaction {
 public:
  explicit Transaction(Database& db, bool immediate = true);
  ~Transaction();
  void commit();

 private:
  Database& db_;
  bool done_ = false;
};

// Integer PRAGMA read, e.g. pragma_int(db, "user_version").
std::int64_t pragma_int(Database& db, const std::string& name);

}  // namespace paxsense::db
