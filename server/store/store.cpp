#include "server/store/store.hpp"

// The store's connections and whole-database operations (open and migrate, backup, schema
// version, checkpoints, counts); the fleet's rows are in store_cars.cpp, store_keys.cpp and
// store_trains.cpp, ingest and its estimates in store_ingest.cpp.
#include <sqlite3.h>

#include "server/store/migrations.hpp"
#include "server/store/read_lease.hpp"

namespace paxsense::server {

Store::ReadLease Store::read() { return ReadLease(*this); }

thread_local Store::ReadScope* Store::scope_ = nullptr;

std::unique_ptr<db::Database> Store::take_reader() {
  {
    std::lock_guard l(pool_mu_);
    if (!pool_.empty()) {
      auto db = std::move(pool_.back());
      pool_.pop_back();
      return db;
    }
  }
  db::OpenOptions o;
  o.read_only = true;
  return std::make_unique<db::Database>(path_, o);
}

void Store::give_back_reader(std::unique_ptr<db::Database> db) {
  std::lock_guard l(pool_mu_);
  if (pool_.size() < 8) pool_.push_back(std::move(db));
}

Store::ReadScope::ReadScope(Store& s) : s_(s) {
  if (s.path_ == ":memory:") return;
  if (scope_) throw std::logic_error("store read scopes do not nest");
  db_ = s.take_reader();
  db_->run("BEGIN");  // deferred: the first read starts the transaction
  scope_ = this;
}

Store::ReadScope::~ReadScope() { end(); }

void Store::ReadScope::end() {
  if (!db_) return;
  if (scope_ == this) scope_ = nullptr;
  try {
    db_->run("COMMIT");  // of a read transaction: ends the snapshot
  } catch (const std::exception&) {
    db_.reset();  // the connection is dropped, not pooled, with its transaction
    return;
  }
  s_.give_back_reader(std::move(db_));
}

Store::Store(const std::string& path) : path_(path) {
  db::OpenOptions o;
  o.synchronous = "FULL";
  o.gather_wal_writes = true;
  writer_ = std::make_unique<db::Database>(path, o);
  apply_migrations(*writer_);
  ingest_group_ = std::make_unique<CommitGroup>(*writer_, write_mu_);
  if (path != ":memory:") checkpointer_ = std::make_unique<db::WalCheckpointer>(*writer_);
}

Store::~Store() = default;

void Store::backup(const std::string& db_path, const std::string& out_path) {
  db::OpenOptions ro;
  ro.read_only = true;
  db::Database src(db_path, ro);
  db::OpenOptions wo;
  wo.wal = false;
  db::Database dst(out_path, wo);
  sqlite3_backup* b = sqlite3_backup_init(dst.handle(), "main", src.handle(), "main");
  if (!b) throw std::runtime_error(std::string("backup: ") + sqlite3_errmsg(dst.handle()));
  int rc;
  do {
    rc = sqlite3_backup_step(b, 256);
    if (rc == SQLITE_BUSY || rc == SQLITE_LOCKED) sqlite3_sleep(20);
  } while (rc == SQLITE_OK || rc == SQLITE_BUSY || rc == SQLITE_LOCKED);
  sqlite3_backup_finish(b);
  if (rc != SQLITE_DONE) throw std::runtime_error(std::string("backup: ") + sqlite3_errstr(rc));
}

std::int64_t Store::database_bytes() {
  auto lease = read();
  return db::pragma_int(*lease, "page_count") * db::pragma_int(*lease, "page_size");
}

std::int64_t Store::set_max_bytes(std::int64_t max_bytes) {
  std::lock_guard l(write_mu_);
  const std::int64_t page = db::pragma_int(*writer_, "page_size");
  // (SQLite's own ceiling, 2^32 − 2 pages, stands for no cap.)
  const std::int64_t pages = max_bytes > 0 ? std::max<std::int64_t>(1, max_bytes / page) : 4294967294LL;
  writer_->exec("PRAGMA max_page_count = " + std::to_string(pages));
  return max_bytes > 0 ? db::pragma_int(*writer_, "max_page_count") * page : 0;
}

int Store::schema_version() {
  std::lock_guard l(write_mu_);
  return static_cast<int>(db::pragma_int(*writer_, "user_version"));
}

std::optional<db::WalCheckpointStats> Store::wal_checkpoints() const {
  if (!checkpointer_) return std::nullopt;
  return checkpointer_->stats();
}

std::int64_t Store::summary_count() {
  auto lease = read();
  // Kept by the writes that add and delete summaries (migration 14); COUNT(*) would read every row
  // (/metrics and /readyz call this).
  db::Statement s(*lease, "SELECT n FROM row_counts WHERE name = 'summaries'");
  return s.step() ? s.int64(0) : 0;
}

}  // namespace paxsense::server
