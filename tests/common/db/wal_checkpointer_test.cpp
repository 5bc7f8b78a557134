#include "common/db/wal_checkpointer.hpp"

#include <catch2/catch.hpp>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>

#include <sqlite3.h>
#include <unistd.h>

#include "common/db/sqlite.hpp"
#include "support/temp_db.hpp"

using namespace paxsense;
using testing::TempDb;

namespace {
db::OpenOptions full() {
  db::OpenOptions o;
  o.synchronous = "FULL";
  return o;
}
// One commit of one ~3 KB row: a table leaf (and now and then an interior page) per commit.
void insert_row(db::Database& w, std::mutex& mu, int id) {
  std::lock_guard l(mu);
  db::Statement s(w, "INSERT INTO t(id, b) VALUES (?, ?)");
  s.bind(1, static_cast<std::int64_t>(id)).bind(2, std::string(3000, static_cast<char>('a' + id % 26))).run();
}
constexpr std::uintmax_t kFrameBytes = 4096 + 24;
}  // namespace

TEST_CASE("WAL checkpointer: replaces the automatic checkpoint, and hands the connection back to it", "[db]") {
  TempDb t("walc-hook");
  db::Database w(t.path.string(), full());
  std::mutex mu;
  CHECK(testing::query_int(w, "PRAGMA wal_autocheckpoint") == 1000);
  {
    db::WalCheckpointer c(w);
    std::lock_guard l(mu);
    CHECK(testing::query_int(w, "PRAGMA wal_autocheckpoint") == 0);  // SQLite reports 0 for a hook of the application's
  }
  CHECK(testing::query_int(w, "PRAGMA wal_autocheckpoint") == 1000);
  CHECK_THROWS_AS(db::WalCheckpointer(w, {.frames = 0}), std::invalid_argument);
  CHECK_THROWS_AS(db::WalCheckpointer(w, {.frames = 10, .reader_wait_ms = -1}), std::invalid_argument);
}

TEST_CASE("WAL checkpointer: one checkpoint per interval under continuous writes and readers, WAL bounded", "[db]") {
  TempDb t("walc-steady");
  db::Database w(t.path.string(), full());
  w.exec("CREATE TABLE t(id INTEGER PRIMARY KEY, b TEXT)");
  std::mutex mu;
  db::WalCheckpointer c(w, {.frames = 100, .reader_wait_ms = 200});
  // Readers in short transactions, as the server's request handlers are: a lookup, then a pause.
  // (Readers inside a transaction all the time would hold a reader slot at nearly every instant
  // the checkpoint tries to take them all, and it would miss most start-overs — SQLite's
  // checkpoint starvation; the next test shows what a reader that stays does.)
  std::atomic<bool> stop{false};
  std::atomic<long> reads{0};
  std::vector<std::thread> readers;
  for (int k = 0; k < 2; ++k)
    readers.emplace_back([&] {
      db::OpenOptions ro;
      ro.read_only = true;
      db::Database r(t.path.string(), ro);
      for (long i = 0; !stop; ++i) {
        {
          db::Statement s(r, "SELECT length(b) FROM t WHERE id = ?");
          s.bind(1, static_cast<std::int64_t>(i % 1000)).step();
        }
        ++reads;
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    });
  const int kRows = 1500;
  std::uintmax_t max_wal = 0;
  for (int i = 0; i < kRows; ++i) {
    insert_row(w, mu, i);
    max_wal = std::max(max_wal, t.wal_bytes());
  }
  stop = true;
  for (auto& r : readers) r.join();
  const auto st = c.stats();
  INFO("checkpoints " << st.checkpoints << ", restarts " << st.restarts << ", frames copied " << st.frames_copied
                      << ", max WAL " << max_wal << " B, reads " << reads.load());
  CHECK(reads > 0);
  CHECK(st.failures == 0);
  // Each commit writes one to four frames (the row's leaf, page 1 as the file grows, now and then
  // an interior page): one checkpoint per 100 frames — not one per commit, as SQLite's own comes
  // to once the WAL stays past its threshold.
  CHECK(st.checkpoints >= kRows / 100 - 1);
  CHECK(st.checkpoints <= kRows * 4 / 100 + 1);
  CHECK(st.restarts >= st.checkpoints - 2);  // short readers leave the WAL within the wait
  CHECK(st.frames_copied >= kRows);
  CHECK(st.frames_copied <= kRows * 4);
  // The WAL starts over after each checkpoint: it stays within about one interval (SQLite's own
  // checkpoint would let it reach 1 000 frames before the first).
  CHECK(max_wal <= 3 * 100 * kFrameBytes);
  {
    std::lock_guard l(mu);
    CHECK(testing::query_int(w, "SELECT count(*) FROM t") == kRows);
    db::Statement ic(w, "PRAGMA integrity_check");
    CHECK((ic.step() && ic.text(0) == "ok"));
  }
}

TEST_CASE("WAL checkpointer: a reader that stays delays the start-over, not every commit", "[db]") {
  TempDb t("walc-longreader");
  db::Database w(t.path.string(), full());
  w.exec("CREATE TABLE t(id INTEGER PRIMARY KEY, b TEXT)");
  std::mutex mu;
  db::WalCheckpointer c(w, {.frames = 50, .reader_wait_ms = 20});
  for (int i = 0; i < 10; ++i) insert_row(w, mu, i);
  // A reader holding a snapshot with frames in the WAL: nothing after it can be copied, and the
  // WAL cannot start over while it stays.
  db::OpenOptions ro;
  ro.read_only = true;
  db::Database r(t.path.string(), ro);
  r.exec("BEGIN");
  CHECK(testing::query_int(r, "SELECT count(*) FROM t") == 10);
  int id = 10;
  for (int i = 0; i < 200; ++i) insert_row(w, mu, id++);
  const auto held = c.stats();
  INFO("checkpoints " << held.checkpoints << ", restarts " << held.restarts);
  CHECK(held.restarts == 0);
  // 200 commits of one to four frames: a checkpoint per 50 frames, not one per commit.
  CHECK(held.checkpoints >= 200 / 50 - 1);
  CHECK(held.checkpoints <= 200 * 4 / 50 + 1);
  const auto wal_held = t.wal_bytes();
  CHECK(wal_held >= 200 * kFrameBytes);  // it had to grow
  r.exec("COMMIT");
  // With the reader gone the next checkpoint leaves the WAL to start over, and it stops growing.
  for (int i = 0; i < 300; ++i) insert_row(w, mu, id++);
  const auto after = c.stats();
  CHECK(after.restarts >= 1);
  CHECK(after.failures == 0);
  CHECK(t.wal_bytes() <= wal_held + 150 * kFrameBytes);
  std::lock_guard l(mu);
  CHECK(testing::query_int(w, "SELECT count(*) FROM t") == id);
}

namespace {
// The default VFS with writes to main database files failing while `fail` is set: a commit in
// WAL mode writes only the WAL, a checkpoint copies pages into the database file. The files are
// the default VFS's own; only their method table is a copy with xWrite replaced.
struct FailingDbWrites {
  static inline std::atomic<bool> fail{false};
  static inline std::atomic<int> refused{0};
  static inline sqlite3_vfs* real = nullptr;
  static inline const sqlite3_io_methods* real_methods = nullptr;
  static inline sqlite3_io_methods methods{};
  sqlite3_vfs vfs{};

  FailingDbWrites() {
    real = sqlite3_vfs_find(nullptr);
    vfs = *real;
    vfs.zName = "paxsense-test-failing-db-writes";
    vfs.xOpen = &open;
    sqlite3_vfs_register(&vfs, 1);  // the default while the test runs
  }
  ~FailingDbWrites() {
    sqlite3_vfs_register(real, 1);
    sqlite3_vfs_unregister(&vfs);
    fail = false;
  }
  static int open(sqlite3_vfs*, const char* name, sqlite3_file* f, int flags, int* out) {
    const int rc = real->xOpen(real, name, f, flags, out);
    if (rc == SQLITE_OK && (flags & SQLITE_OPEN_MAIN_DB) && f->pMethods) {
      if (!real_methods) real_methods = f->pMethods, methods = *f->pMethods, methods.xWrite = &write;
      if (f->pMethods == real_methods) f->pMethods = &methods;
    }
    return rc;
  }
  static int write(sqlite3_file* f, const void* data, int n, sqlite3_int64 off) {
    if (fail) return ++refused, SQLITE_IOERR_WRITE;
    return real_methods->xWrite(f, data, n, off);
  }
};
}  // namespace

TEST_CASE("WAL checkpointer: a failing checkpoint is counted, leaves commits alone, and is retried an interval later", "[db]") {
  TempDb t("walc-fail");
  FailingDbWrites shim;
  db::Database w(t.path.string(), full());
  w.exec("CREATE TABLE t(id INTEGER PRIMARY KEY, b TEXT)");
  std::mutex mu;
  db::WalCheckpointer c(w, {.frames = 50, .reader_wait_ms = 20});
  int id = 0;
  for (; id < 20; ++id) insert_row(w, mu, id);
  // The database file refuses writes: every commit still succeeds (it writes the WAL), each
  // checkpoint fails, and the next attempt comes an interval later, not at every commit.
  FailingDbWrites::fail = true;
  for (int i = 0; i < 300; ++i) REQUIRE_NOTHROW(insert_row(w, mu, id++));
  const auto failing = c.stats();
  INFO("checkpoints " << failing.checkpoints << ", failures " << failing.failures << ", writes refused " << FailingDbWrites::refused.load()
                      << ", last error: " << failing.last_error);
  CHECK(FailingDbWrites::refused > 0);
  CHECK(failing.failures >= 300 / 50 - 1);
  CHECK(failing.failures == failing.checkpoints - failing.restarts);
  CHECK(failing.checkpoints <= 300 * 4 / 50 + 2);
  CHECK(failing.last_error.find("I/O") != std::string::npos);
  CHECK(t.wal_bytes() >= 300 * kFrameBytes);  // the frames stayed in the WAL
  // The fault cleared: the next checkpoint copies everything and the WAL starts over.
  FailingDbWrites::fail = false;
  for (int i = 0; i < 120; ++i) insert_row(w, mu, id++);
  const auto after = c.stats();
  CHECK(after.restarts > failing.restarts);
  CHECK(after.failures == failing.failures);
  CHECK(after.frames_copied >= 320);
  std::lock_guard l(mu);
  CHECK(testing::query_int(w, "SELECT count(*) FROM t") == id);
  db::Statement ic(w, "PRAGMA integrity_check");
  CHECK((ic.step() && ic.text(0) == "ok"));
}
