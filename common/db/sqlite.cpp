#include "common/db/sqlite.hpp"

#include "common/db/wal_gather_vfs.hpp"

#include <sqlite3.h>

#include <mutex>

namespace paxsense::db {
namespace {
// Once per process, before the first connection: no memory statistics. With them on (SQLite's
// default) every allocation inside SQLite takes one process-wide mutex, which serialises the
// server's threads on it (each connection here is used by one thread at a time and opened with
// SQLITE_OPEN_NOMUTEX, so nothing else needs that mutex).
void configure_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    sqlite3_config(SQLITE_CONFIG_MEMSTATUS, 0);  // SQLITE_MISUSE if SQLite was initialised already: then it stays on
    sqlite3_initialize();
  });
}

[[noreturn]] void fail(sqlite3* db, int rc, const std::string& ctx) {
  const int ext = db ? sqlite3_extended_errcode(db) : rc;
  throw SqliteError(ext, ctx + ": " + (db ? sqlite3_errmsg(db) : sqlite3_errstr(rc)));
}
}  // namespace

Database::Database(const std::string& path, const OpenOptions& opt) : path_(path) {
  configure_once();
  int flags = opt.read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE;
  if (opt.create && !opt.read_only) flags |= SQLITE_OPEN_CREATE;
  flags |= SQLITE_OPEN_NOMUTEX;
  const char* vfs = nullptr;
  if (opt.gather_wal_writes) {
    if (std::string(opt.synchronous) != "FULL")
      throw std::invalid_argument("gathered WAL writes need synchronous=FULL (common/db/wal_gather_vfs.hpp)");
    vfs = wal_gather_vfs();
  }
  const int rc = sqlite3_open_v2(path.c_str(), &db_, flags, vfs);
  if (rc != SQLITE_OK) {
    std::string msg = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close(db_);
    db_ = nullptr;
    throw SqliteError(rc, "cannot open database '" + path + "': " + msg);
  }
  sqlite3_extended_result_codes(db_, 1);
  busy_timeout_ms_ = opt.busy_timeout_ms;
  sqlite3_busy_timeout(db_, opt.busy_timeout_ms);
  exec("PRAGMA foreign_keys=ON");
  // Statement journals and temporary tables in memory: a savepoint's sub-journal (the store's
  // group commit opens one per upload) otherwise spills to a temporary file past 64 KiB, one file
  // created, written and deleted per transaction.
  exec("PRAGMA temp_store=MEMORY");
  if (opt.wal && path != ":memory:" && !opt.read_only) exec("PRAGMA journal_mode=WAL");
  if (!opt.read_only) exec(std::string("PRAGMA synchronous=") + opt.synchronous);
}

Database::~Database() {
  for (auto& [sql, v] : cache_)
    for (sqlite3_stmt* st : v) sqlite3_finalize(st);
  sqlite3_close_v2(db_);
}

sqlite3_stmt* Database::take_prepared(const std::string& sql) {
  if (auto it = cache_.find(sql); it != cache_.end() && !it->second.empty()) {
    sqlite3_stmt* st = it->second.back();
    it->second.pop_back();
    --cached_;
    return st;
  }
  sqlite3_stmt* st = nullptr;
  const int rc = sqlite3_prepare_v3(db_, sql.c_str(), static_cast<int>(sql.size()), SQLITE_PREPARE_PERSISTENT, &st, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(st);
    fail(db_, rc, "prepare");
  }
  return st;
}

void Database::give_back(std::string&& sql, sqlite3_stmt* st) {
  sqlite3_reset(st);
  sqlite3_clear_bindings(st);
  if (cached_ >= kMaxCached) {
    sqlite3_finalize(st);
    return;
  }
  cache_[std::move(sql)].push_back(st);
  ++cached_;
}

void Database::run(const std::string& sql) { Statement(*this, sql).run(); }

void Database::exec(const std::string& sql) {
  char* err = nullptr;
  const int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    std::string msg = err ? err : sqlite3_errstr(rc);
    sqlite3_free(err);
    throw SqliteError(sqlite3_extended_errcode(db_), "sql failed: " + msg);
  }
}

std::int64_t Database::last_insert_rowid() const { return sqlite3_last_insert_rowid(db_); }
int Database::changes() const { return sqlite3_changes(db_); }

Statement::Statement(Database& db, const std::string& sql) : db_(db), sql_(sql), st_(db.take_prepared(sql)) {}

Statement::~Statement() { db_.give_back(std::move(sql_), st_); }

Statement& Statement::bind(int i, std::int64_t v) {
  if (int rc = sqlite3_bind_int64(st_, i, v); rc != SQLITE_OK) fail(db_.handle(), rc, "bind");
  return *this;
}
Statement& Statement::bind(int i, double v) {
  if (int rc = sqlite3_bind_double(st_, i, v); rc != SQLITE_OK) fail(db_.handle(), rc, "bind");
  return *this;
}
Statement& Statement::bind(int i, std::string_view t) {
  if (int rc = sqlite3_bind_text(st_, i, t.data(), static_cast<int>(t.size()), SQLITE_TRANSIENT); rc != SQLITE_OK)
    fail(db_.handle(), rc, "bind");
  return *this;
}
Statement& Statement::bind_blob(int i, const void* data, std::size_t n) {
  if (int rc = sqlite3_bind_blob(st_, i, data, static_cast<int>(n), SQLITE_TRANSIENT); rc != SQLITE_OK)
    fail(db_.handle(), rc, "bind");
  return *this;
}
Statement& Statement::bind_static(int i, std::string_view t) {
  if (int rc = sqlite3_bind_text(st_, i, t.data(), static_cast<int>(t.size()), SQLITE_STATIC); rc != SQLITE_OK) fail(db_.handle(), rc, "bind");
  return *this;
}
Statement& Statement::bind_blob_static(int i, const void* data, std::size_t n) {
  if (int rc = sqlite3_bind_blob(st_, i, data, static_cast<int>(n), SQLITE_STATIC); rc != SQLITE_OK) fail(db_.handle(), rc, "bind");
  return *this;
}
Statement& Statement::bind_null(int i) {
  if (int rc = sqlite3_bind_null(st_, i); rc != SQLITE_OK) fail(db_.handle(), rc, "bind");
  return *this;
}

bool Statement::step() {
  const int rc = sqlite3_step(st_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  fail(db_.handle(), rc, "step");
}

void Statement::reset() {
  sqlite3_reset(st_);
  sqlite3_clear_bindings(st_);
}

bool Statement::is_null(int c) const { return sqlite3_column_type(st_, c) == SQLITE_NULL; }
std::int64_t Statement::int64(int c) const { return sqlite3_column_int64(st_, c); }
double Statement::real(int c) const { return sqlite3_column_double(st_, c); }
std::string Statement::text(int c) const {
  const auto* p = sqlite3_column_text(st_, c);
  return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(st_, c))) : std::string();
}
std::vector<std::uint8_t> Statement::blob(int c) const {
  const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(st_, c));
  const int n = sqlite3_column_bytes(st_, c);
  return p ? std::vector<std::uint8_t>(p, p + n) : std::vector<std::uint8_t>();
}

Transaction::Transaction(Database& db, bool immediate) : db_(db) { db_.run(immediate ? "BEGIN IMMEDIATE" : "BEGIN"); }
Transaction::~Transaction() {
  if (!done_) {
    try {
      db_.run("ROLLBACK");
    } catch (...) {
    }
  }
}
void Transaction::commit() {
  db_.run("COMMIT");
  done_ = true;
}

std::int64_t pragma_int(Database& db, const std::string& name) {
  Statement s(db, "PRAGMA " + name);
  return s.step() ? s.int64(0) : 0;
}

}  // namespace paxsense::db
