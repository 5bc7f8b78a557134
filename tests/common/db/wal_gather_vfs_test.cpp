#include "common/db/wal_gather_vfs.hpp"

#include <catch2/catch.hpp>
#include <csignal>
#include <filesystem>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include "common/db/sqlite.hpp"
#include "support/temp_db.hpp"

using namespace paxsense;
using testing::TempDb;

namespace {
bool integrity_ok(db::Database& d) {
  db::Statement ic(d, "PRAGMA integrity_check");
  return ic.step() && ic.text(0) == "ok";
}
db::OpenOptions gathered() {
  db::OpenOptions o;
  o.synchronous = "FULL";
  o.gather_wal_writes = true;
  return o;
}
void insert_rows(db::Database& w, int from, int n, int bytes) {
  db::Transaction t(w);
  db::Statement s(w, "INSERT INTO t(id, b) VALUES (?, ?)");
  for (int k = 0; k < n; ++k) {
    s.reset();
    s.bind(1, static_cast<std::int64_t>(from + k)).bind(2, std::string(static_cast<std::size_t>(bytes), static_cast<char>('a' + k % 26))).run();
  }
  t.commit();
}
}  // namespace

TEST_CASE("gathered WAL writes: one call per commit, visible to other connections at once", "[db]") {
  TempDb t("walg-visible");
  db::Database w(t.path.string(), gathered());
  w.exec("CREATE TABLE t(id INTEGER PRIMARY KEY, b TEXT)");
  db::OpenOptions ro;
  ro.read_only = true;
  db::Database r(t.path.string(), ro);  // the default VFS
  const auto before = db::wal_gather_stats();
  for (int tx = 0; tx < 50; ++tx) {
    insert_rows(w, tx * 10, 10, 1500);  // about 5 pages and their index page a commit
    // Committed means readable by another connection, with every byte.
    CHECK(testing::query_int(r, "SELECT COUNT(*) FROM t") == (tx + 1) * 10);
    CHECK(testing::query_int(r, "SELECT SUM(length(b)) FROM t") == (tx + 1) * 10 * 1500);
  }
  const auto after = db::wal_gather_stats();
  // Each frame is two writes (header, page): gathered, a commit is about one call.
  CHECK(after.writes - before.writes >= 10 * (after.calls - before.calls));
  CHECK(integrity_ok(w));
}

TEST_CASE("gathered WAL writes: checkpoints, WAL restarts and large pages keep every row", "[db]") {
  TempDb t("walg-pages");
  {
    db::Database w(t.path.string(), gathered());
    w.exec("PRAGMA page_size=65536; CREATE TABLE t(id INTEGER PRIMARY KEY, b TEXT)");  // frames of 64 KiB: a few per buffer
    for (int tx = 0; tx < 40; ++tx) {
      insert_rows(w, tx * 20, 20, 9000);
      if (tx % 10 == 9) w.exec("PRAGMA wal_checkpoint(PASSIVE)");  // the next commit restarts the WAL at offset 0
    }
  }
  db::Database again(t.path.string(), db::OpenOptions{});
  CHECK(testing::query_int(again, "SELECT COUNT(*) FROM t") == 800);
  CHECK(testing::query_int(again, "SELECT SUM(length(b)) FROM t") == 800 * 9000);
  CHECK(integrity_ok(again));
}

TEST_CASE("gathered WAL writes: kill -9 loses no commit that returned", "[db]") {
  TempDb t("walg-kill");
  {
    db::Database w(t.path.string(), gathered());
    w.exec("CREATE TABLE t(id INTEGER PRIMARY KEY, b TEXT)");
  }
  int fds[2];
  REQUIRE(::pipe(fds) == 0);
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    ::close(fds[0]);
    try {
      db::Database w(t.path.string(), gathered());
      for (int tx = 0;; ++tx) {
        insert_rows(w, tx * 7, 7, 2500);
        const int done = tx + 1;  // reported only after commit() returned
        if (::write(fds[1], &done, sizeof done) != sizeof done) ::_exit(3);
      }
    } catch (...) {
      ::_exit(2);
    }
  }
  ::close(fds[1]);
  int acked = 0, v = 0;
  while (acked < 150 && ::read(fds[0], &v, sizeof v) == sizeof v) acked = v;
  ::kill(child, SIGKILL);  // mid-transaction, most likely: its next commit is under way
  int status = 0;
  ::waitpid(child, &status, 0);
  while (::read(fds[0], &v, sizeof v) == sizeof v) acked = v;  // acknowledgements still in the pipe
  ::close(fds[0]);
  REQUIRE(acked >= 150);
  db::Database after(t.path.string(), db::OpenOptions{});
  const std::int64_t rows = testing::query_int(after, "SELECT COUNT(*) FROM t");
  CHECK(rows >= 7 * acked);
  CHECK(rows % 7 == 0);  // whole transactions only
  CHECK(integrity_ok(after));
}

TEST_CASE("gathered WAL writes need synchronous=FULL", "[db]") {
  TempDb t("walg-normal");
  db::OpenOptions o = gathered();
  o.synchronous = "NORMAL";
  CHECK_THROWS_AS(db::Database(t.path.string(), o), std::invalid_argument);
}
