#include "common/db/wal_checkpointer.hpp"

#include <cstring>
#include <stdexcept>

#include <sqlite3.h>

namespace paxsense::db {

WalCheckpointer::WalCheckpointer(Database& db, const WalCheckpointerOptions& opt) : db_(db), opt_(opt) {
  if (opt.frames < 1) throw std::invalid_argument("WAL checkpoint interval must be at least one frame");
  if (opt.reader_wait_ms < 0) throw std::invalid_argument("WAL checkpoint reader wait must not be negative");
  sqlite3_wal_hook(db_.handle(), &WalCheckpointer::on_commit, this);  // replaces the automatic checkpoint
}

WalCheckpointer::~WalCheckpointer() { sqlite3_wal_autocheckpoint(db_.handle(), 1000); }  // SQLite's default

WalCheckpointStats WalCheckpointer::stats() const {
  std::lock_guard l(stats_mu_);
  return stats_;
}

// Called by SQLite in the committing thread after each commit (durable, write lock released),
// with the frames now in the WAL.
int WalCheckpointer::on_commit(void* self, sqlite3*, const char* schema, int frames) {
  auto* me = static_cast<WalCheckpointer*>(self);
  if (std::strcmp(schema, "main") != 0) return SQLITE_OK;
  if (frames < me->base_) me->base_ = me->backfilled_ = 0;  // the WAL started over
  if (frames - me->base_ >= me->opt_.frames) me->checkpoint(frames);
  return SQLITE_OK;
}

void WalCheckpointer::checkpoint(int frames) {
  sqlite3* h = db_.handle();
  int log = 0, copied = 0;
  sqlite3_busy_timeout(h, opt_.reader_wait_ms);
  const int rc = sqlite3_wal_checkpoint_v2(h, "main", SQLITE_CHECKPOINT_RESTART, &log, &copied);
  const std::string err = rc != SQLITE_OK && rc != SQLITE_BUSY ? sqlite3_errmsg(h) : "";
  sqlite3_busy_timeout(h, db_.busy_timeout_ms());
  // Frames still in the WAL count from here: the next checkpoint comes an interval later (or
  // sooner only if the WAL started over, which the next commit's smaller count shows). A
  // checkpoint that could not run reports no count (-1): the WAL holds at least the frames of
  // this commit, and the next attempt comes an interval after them, not at the next commit.
  base_ = log > 0 ? log : (log < 0 ? frames : 0);
  const int newly = copied > backfilled_ ? copied - backfilled_ : 0;  // SQLite counts all copied frames in the WAL
  if (copied > 0) backfilled_ = copied;
  std::lock_guard l(stats_mu_);
  ++stats_.checkpoints;
  if (rc == SQLITE_OK) ++stats_.restarts;
  stats_.frames_copied += newly;
  if (rc != SQLITE_OK && rc != SQLITE_BUSY) {
    ++stats_.failures;
    stats_.last_error = std::string(sqlite3_errstr(rc)) + ": " + err;
  }
}

}  // namespace paxsense::db
