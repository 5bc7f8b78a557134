#include "server/store/commit_group.hpp"

#include <catch2/catch.hpp>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "support/temp_db.hpp"

using namespace paxsense;
using namespace paxsense::server;

namespace {
// A write that holds its commit open until `n` more writes are queued behind it (at most 10 s),
// so that those form one group. Returns once the write is running, its group taken.
std::thread hold_commit_until_queued(CommitGroup& g, std::size_t n) {
  auto leading = std::make_shared<std::atomic<bool>>(false);
  std::thread first([&g, n, leading] {
    g.run([&] {
      *leading = true;
      const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (g.queued() < n && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    });
  });
  while (!*leading) std::this_thread::yield();
  return first;
}
}  // namespace

TEST_CASE("commit group: concurrent writes share commits, each returns once committed", "[store]") {
  testing::TempDb t("cg");
  db::OpenOptions o;
  o.synchronous = "FULL";
  db::Database d(t.path.string(), o);
  d.exec("CREATE TABLE r(thread INTEGER, i INTEGER)");
  std::mutex mu;
  CommitGroup g(d, mu);
  constexpr int kThreads = 8, kEach = 40;
  std::atomic<int> visible_after_return{0};
  std::vector<std::thread> ts;
  for (int k = 0; k < kThreads; ++k)
    ts.emplace_back([&, k] {
      db::OpenOptions ro;
      ro.read_only = true;
      db::Database reader(t.path.string(), ro);  // another connection sees only committed rows
      for (int i = 0; i < kEach; ++i) {
        g.run([&] { db::Statement(d, "INSERT INTO r VALUES (" + std::to_string(k) + "," + std::to_string(i) + ")").run(); });
        if (testing::query_int(reader, "SELECT count(*) FROM r WHERE thread = " + std::to_string(k) + " AND i = " + std::to_string(i)) == 1)
          ++visible_after_return;
      }
    });
  for (auto& th : ts) th.join();
  CHECK(visible_after_return == kThreads * kEach);
  CHECK(testing::query_int(d, "SELECT count(*) FROM r") == kThreads * kEach);
  CHECK(g.writes() == static_cast<std::size_t>(kThreads * kEach));
  CHECK(g.commits() <= g.writes());
  INFO("commits " << g.commits() << " for " << g.writes() << " writes");
  CHECK(g.commits() >= 1);
}

TEST_CASE("commit group: a failing write is rolled back alone; a failed commit fails the group", "[store]") {
  testing::TempDb t("cg");
  db::Database d(t.path.string());
  d.exec("CREATE TABLE p(id INTEGER PRIMARY KEY);"
         "CREATE TABLE c(p INTEGER REFERENCES p(id) DEFERRABLE INITIALLY DEFERRED, v INTEGER)");
  std::mutex mu;
  CommitGroup g(d, mu);
  // A write that throws after changing rows: its rows go, the exception reaches its caller.
  CHECK_THROWS_WITH(g.run([&] {
    d.run("INSERT INTO p VALUES (1)");
    throw std::runtime_error("bad upload");
  }),
                    "bad upload");
  g.run([&] { d.run("INSERT INTO p VALUES (2)"); });
  CHECK(testing::query_int(d, "SELECT count(*) FROM p") == 1);
  CHECK(testing::query_int(d, "SELECT id FROM p") == 2);
  // Writes whose transaction cannot commit (a deferred foreign key, checked at COMMIT): the
  // writes grouped with it fail with it, and nothing of the group is stored. A first write holds
  // its commit open until two more are queued behind it; those two then form one group.
  std::atomic<int> failed{0};
  std::thread first = hold_commit_until_queued(g, 2);
  auto attempt = [&](const char* sql) {
    try {
      g.run([&] { d.run(sql); });
    } catch (const db::SqliteError& e) {
      CHECK(e.is_constraint());
      ++failed;
    }
  };
  std::thread a([&] { attempt("INSERT INTO c VALUES (99, 1)"); });  // no parent 99
  std::thread b([&] { attempt("INSERT INTO p VALUES (3)"); });
  first.join();
  a.join();
  b.join();
  CHECK(g.commits() == 4);  // the two before, the first's, and one for a and b together
  CHECK(failed == 2);
  CHECK(testing::query_int(d, "SELECT count(*) FROM p WHERE id = 3") == 0);
  CHECK(testing::query_int(d, "SELECT count(*) FROM c") == 0);
}

namespace {
// A file database with table p and a commit group on it.
struct GroupOnP {
  testing::TempDb t{"cg"};
  db::Database d{t.path.string()};
  std::mutex mu;
  CommitGroup g{d, mu};
  GroupOnP() { d.exec("CREATE TABLE p(id INTEGER PRIMARY KEY)"); }
};
}  // namespace

TEST_CASE("commit group: a write that throws in a group of several is rolled back alone, the others stored", "[store]") {
  GroupOnP w;
  auto& d = w.d;
  auto& g = w.g;
  // A first write holds its commit open until three more are queued behind it; those three then
  // form one group, whose middle write throws after changing rows.
  std::thread first = hold_commit_until_queued(g, 3);
  std::atomic<int> runs_ok{0}, runs_bad{0};
  std::atomic<bool> bad_threw{false};
  std::vector<std::thread> ts;
  auto queue_write = [&](std::function<void()> write) {
    const std::size_t before = g.queued();
    ts.emplace_back(std::move(write));
    // Queued in this order (the group runs its writes in the order they were queued).
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (g.queued() == before && std::chrono::steady_clock::now() < end) std::this_thread::yield();
  };
  queue_write([&] { g.run([&] { ++runs_ok, d.run("INSERT INTO p VALUES (10)"); }); });
  queue_write([&] {
    try {
      g.run([&] {
        ++runs_bad;
        d.run("INSERT INTO p VALUES (20)");
        throw std::runtime_error("bad upload");
      });
    } catch (const std::runtime_error& e) {
      bad_threw = std::string(e.what()) == "bad upload";
    }
  });
  queue_write([&] { g.run([&] { ++runs_ok, d.run("INSERT INTO p VALUES (30)"); }); });
  first.join();
  for (auto& th : ts) th.join();
  CHECK(bad_threw);
  CHECK(g.commits() == 2);  // the first's, and one for the three
  CHECK(testing::query_int(d, "SELECT count(*) FROM p WHERE id IN (10, 30)") == 2);
  CHECK(testing::query_int(d, "SELECT count(*) FROM p WHERE id = 20") == 0);
  // Together first (the third write not reached), then each under its savepoint.
  CHECK(runs_bad == 2);
  CHECK(runs_ok == 3);
}

TEST_CASE("commit group: writes that succeed run once, without a savepoint", "[store]") {
  GroupOnP w;
  int runs = 0;
  w.g.run([&] {
    ++runs;
    // Inside a savepoint named "write" this would release it; outside one it fails.
    CHECK_THROWS_AS(w.d.run("RELEASE write"), db::SqliteError);
    w.d.run("INSERT INTO p VALUES (1)");
  });
  CHECK(runs == 1);
  CHECK(testing::query_int(w.d, "SELECT count(*) FROM p") == 1);
}
