#include "common/db/sqlite.hpp"

#include <catch2/catch.hpp>
#include <cstdint>
#include <string>
#include <vector>

using namespace paxsense;

TEST_CASE("sqlite: a reused prepared statement starts clean", "[db]") {
  db::Database d(":memory:");
  d.exec("CREATE TABLE t(a INTEGER, b TEXT)");
  for (int i = 0; i < 3; ++i) db::Statement(d, "INSERT INTO t VALUES (?, ?)").bind(1, i).bind(2, "x" + std::to_string(i)).run();
  {
    // Left mid-iteration: the next use of the same SQL must not continue from here.
    db::Statement s(d, "SELECT a FROM t ORDER BY a");
    REQUIRE(s.step());
    CHECK(s.int64(0) == 0);
  }
  db::Statement s(d, "SELECT a FROM t ORDER BY a");
  REQUIRE(s.step());
  CHECK(s.int64(0) == 0);
  // The same SQL twice at once on one connection: two statements.
  db::Statement s2(d, "SELECT a FROM t ORDER BY a");
  REQUIRE(s2.step());
  REQUIRE(s.step());
  CHECK(s.int64(0) == 1);
  CHECK(s2.int64(0) == 0);
  {
    // Bindings do not carry over: an unbound parameter is NULL.
    db::Statement q(d, "SELECT count(*) FROM t WHERE a = ?");
    q.bind(1, 2);
    REQUIRE(q.step());
    CHECK(q.int64(0) == 1);
  }
  db::Statement q(d, "SELECT count(*) FROM t WHERE a = ?");
  REQUIRE(q.step());
  CHECK(q.int64(0) == 0);
}

TEST_CASE("sqlite: run() executes one statement, errors are thrown", "[db]") {
  db::Database d(":memory:");
  d.run("CREATE TABLE t(a INTEGER PRIMARY KEY)");
  d.run("INSERT INTO t VALUES (1)");
  CHECK_THROWS_AS(d.run("INSERT INTO t VALUES (1)"), db::SqliteError);
  CHECK_THROWS_AS(d.run("INSERT INTO nowhere VALUES (1)"), db::SqliteError);
  d.run("INSERT INTO t VALUES (2)");  // the failed statement left nothing behind
  db::Statement s(d, "SELECT count(*) FROM t");
  REQUIRE(s.step());
  CHECK(s.int64(0) == 2);
}

TEST_CASE("sqlite: values bound in place are stored as they were at the step, and not kept after it", "[db]") {
  db::Database d(":memory:");
  d.exec("CREATE TABLE t(a TEXT, b BLOB)");
  std::string text = "car-1";
  std::vector<std::uint8_t> bytes{1, 2, 3, 0, 4};
  {
    db::Statement ins(d, "INSERT INTO t VALUES (?, ?)");
    ins.bind_static(1, text).bind_blob_static(2, bytes.data(), bytes.size()).run();
    ins.reset();
    // The same buffers changed, bound again: the second row holds the new values.
    text = "car-2", bytes[0] = 9;
    ins.bind_static(1, text).bind_blob_static(2, bytes.data(), bytes.size()).run();
  }
  // The buffers changed after the steps: the rows keep what was stored.
  text = "changed", bytes.assign(5, 7);
  db::Statement s(d, "SELECT a, b FROM t ORDER BY rowid");
  REQUIRE(s.step());
  CHECK(s.text(0) == "car-1");
  CHECK(s.blob(1) == std::vector<std::uint8_t>{1, 2, 3, 0, 4});
  REQUIRE(s.step());
  CHECK(s.text(0) == "car-2");
  CHECK(s.blob(1) == std::vector<std::uint8_t>{9, 2, 3, 0, 4});
  CHECK_FALSE(s.step());
  // A statement taken again from the cache has no binding left pointing at the old buffers.
  db::Statement again(d, "INSERT INTO t VALUES (?, ?)");
  again.run();
  db::Statement n(d, "SELECT count(*) FROM t WHERE a IS NULL AND b IS NULL");
  REQUIRE(n.step());
  CHECK(n.int64(0) == 1);
}
