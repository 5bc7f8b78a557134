#include "server/feed/outbox.hpp"

#include <catch2/catch.hpp>

using paxsense::server::Outbox;

namespace {
Outbox::Message msg(const std::string& s) { return std::make_shared<const std::string>(s); }
}  // namespace

TEST_CASE("outbox: sends up to its window, then coalesces per key, oldest key first", "[feed][outbox]") {
  Outbox o(2, 5.0);
  CHECK(o.offer("car:a", msg("a1"), 0.0));
  CHECK(o.offer("car:b", msg("b1"), 0.0));
  CHECK(o.in_flight() == 2);
  // Window full: queued, and a newer message for the same key replaces the older.
  CHECK_FALSE(o.offer("car:a", msg("a2"), 0.1));
  CHECK_FALSE(o.offer("car:c", msg("c1"), 0.2));
  CHECK_FALSE(o.offer("car:a", msg("a3"), 0.3));
  CHECK(o.backlog() == 2);
  CHECK(o.coalesced() == 1);
  // A heartbeat (empty key) is dropped rather than queued.
  CHECK_FALSE(o.offer("", msg("hb"), 0.3));
  CHECK(o.backlog() == 2);
  auto n = o.on_sent();
  REQUIRE(n);
  CHECK(**n == "a3");
  n = o.on_sent();
  REQUIRE(n);
  CHECK(**n == "c1");
  CHECK(o.backlog() == 0);
  CHECK(o.in_flight() == 2);
  CHECK_FALSE(o.on_sent());
  CHECK_FALSE(o.on_sent());
  CHECK(o.in_flight() == 0);
  // Order is kept while there is a backlog: a new key waits behind it even if a slot frees.
  CHECK(o.offer("x", msg("x"), 1.0));
  CHECK(o.offer("y", msg("y"), 1.0));
  CHECK_FALSE(o.offer("z", msg("z"), 1.0));
  CHECK(*o.on_sent().value() == "z");
}

TEST_CASE("outbox: a backlog that lasts longer than the limit is behind; catching up clears it", "[feed][outbox]") {
  Outbox o(1, 5.0);
  CHECK(o.offer("a", msg("1"), 10.0));
  CHECK_FALSE(o.offer("b", msg("2"), 10.0));
  CHECK_FALSE(o.behind(14.9));
  CHECK(o.behind(15.1));
  // Draining part of a backlog does not reset its age.
  CHECK_FALSE(o.offer("c", msg("3"), 15.2));
  CHECK(o.on_sent());
  CHECK(o.backlog() == 1);
  CHECK(o.behind(15.3));
  // Once empty it is not behind any more.
  CHECK(o.on_sent());
  CHECK_FALSE(o.on_sent());
  CHECK(o.backlog() == 0);
  CHECK_FALSE(o.behind(100.0));
}
