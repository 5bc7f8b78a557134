#pragma once
// WAL checkpoints for one writer connection, every N frames, in the committing thread.
//
// SQLite's automatic checkpoint is PASSIVE and runs in the committing thread after every commit
// that leaves 1 000 frames or more in the WAL. Under continuous writes with concurrent readers it
// degrades: a checkpoint copies only up to the oldest reader's snapshot, and the WAL starts over
// from its beginning only when a writer begins with nothing left to copy and no reader in the WAL.
// Both rarely hold, so the WAL stays past the threshold and most commits run a checkpoint of their
// own — a second and third sync in the commit, and a copy of the commit's pages into the database
// file, all while the writer lock is held (docs/performance.md, the ingest section).
//
// A WalCheckpointer replaces that for one connection. After a commit that brings the WAL
// `frames` frames past its last checkpoint, the committing thread — its commit already durable,
// SQLite's write lock released, the application's own writer lock still held, so nothing else
// commits meanwhile — runs a RESTART checkpoint: every frame copied, the database synced, and up to
// `reader_wait_ms` of waiting for readers to leave the WAL, so that the next commit writes the WAL
// from its beginning again. A reader that stays longer only delays the start-over: the copy is
// done, and the next checkpoint comes `frames` frames later, not at the next commit. (On a thread
// of its own the checkpoint starves: std::mutex is not fair, and a busy writer takes its lock
// back before a waiting checkpoint thread wakes — measured in the test, 13 checkpoints where 45
// were due and a WAL five times the interval.)
//
// Contract: construct after the connection is in WAL mode and destroy before it, both while no
// other thread uses the connection (the destructor hands it back to SQLite's automatic
// checkpoint). A failing checkpoint is counted and its message kept (stats()); the frames stay in
// the WAL and the first commit an interval later tries again (a fault that persists costs one
// failed attempt per interval, not one per commit). The commit itself is not affected.

#include <cstdint>
#include <mutex>
#include <string>

#include "common/db/sqlite.hpp"

namespace paxsense::db {

struct WalCheckpointerOptions {
  int frames = 4000;          // WAL frames between checkpoints (4 KiB pages: 16 MiB)
  int reader_wait_ms = 200;   // how long a checkpoint waits for readers to leave the WAL
};

struct WalCheckpointStats {
  std::int64_t checkpoints = 0;     // run, successful or not
  std::int64_t restarts = 0;        // of those, how many left the WAL to start over
  std::int64_t frames_copied = 0;   // frames the checkpoints copied into the database file
  std::int64_t failures = 0;
  std::string last_error;
};

class WalCheckpointer {
 public:
  explicit WalCheckpointer(Database& db, const WalCheckpointerOptions& opt = {});
  ~WalCheckpointer();
  WalCheckpointer(const WalCheckpointer&) = delete;
  WalCheckpointer& operator=(const WalCheckpointer&) = delete;
  WalCheckpointStats stats() const;

 private:
  static int on_commit(void* self, struct sqlite3* db, const char* schema, int frames);
  void checkpoint(int frames);  // frames: in the WAL after the commit that calls it

  Database& db_;
  const WalCheckpointerOptions opt_;
  int base_ = 0;                 // WAL frames left by the last checkpoint (0 once the WAL started over)
  int backfilled_ = 0;           // of those, frames already copied
  mutable std::mutex stats_mu_;  // stats() may be read from any thread
  WalCheckpointStats stats_;
};

}  // namespace paxsense::db
