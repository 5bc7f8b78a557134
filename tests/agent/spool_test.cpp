#include "agent/spool.hpp"

#include <catch2/catch.hpp>
#include <filesystem>

using namespace paxsense::agent;

namespace {
std::string temp_dir(const char* tag) {
  auto d = std::filesystem::temp_directory_path() / (std::string("paxsense-spool-") + tag + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d.string();
}
}  // namespace

TEST_CASE("spool keeps records and counters across reopening", "[spool]") {
  const auto dir = temp_dir("reopen");
  {
    Spool s(dir, 100);
    CHECK(s.next_seq() == 1);
    s.append(1, {1, 2, 3}, 2, 1);
    s.append(2, {4, 5}, 3, 2);
    CHECK(s.depth() == 2);
  }
  {
    Spool s(dir, 100);
    CHECK(s.depth() == 2);
    CHECK(s.next_seq() == 3);
    CHECK(s.next_ride_seq() == 2);
    auto recs = s.peek(10);
    REQUIRE(recs.size() == 2);
    CHECK(recs[0].seq == 1);
    CHECK(recs[1].wire == std::vector<std::uint8_t>{4, 5});
    s.remove({1});
    s.quarantine(2, "HTTP 400: bad");
    CHECK(s.depth() == 0);
    CHECK(s.quarantined() == 1);
    CHECK(s.peek(10).empty());
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("spool drops the oldest beyond its bound and counts them", "[spool]") {
  const auto dir = temp_dir("bound");
  Spool s(dir, 3);
  for (std::uint64_t i = 1; i <= 5; ++i) s.append(i, {static_cast<std::uint8_t>(i)}, i + 1, 1);
  CHECK(s.depth() == 3);
  CHECK(s.drops() == 2);
  CHECK(s.peek(1)[0].seq == 3);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a corrupt spool file is reported with its path", "[spool]") {
  const auto dir = temp_dir("corrupt");
  std::filesystem::create_directories(dir);
  {
    std::FILE* f = std::fopen((dir + "/spool.db").c_str(), "w");
    std::fputs("this is not a database, just text that is long enough to look like a header......", f);
    std::fclose(f);
  }
  CHECK_THROWS_WITH(Spool(dir, 10), Catch::Contains("spool.db"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a full spool (size cap or disk full) counts what it cannot store and recovers", "[spool]") {
  const auto dir = temp_dir("full");
  std::int64_t stored = 0, refused = 0;
  {
    Spool s(dir, 100000, 64 * 1024);  // 64 KiB: a few dozen 400-byte summaries
    const std::vector<std::uint8_t> wire(400, 0x5a);
    for (std::uint64_t i = 1; i <= 400; ++i) (s.append(i, wire, i + 1, 1) ? stored : refused)++;
    CHECK(stored > 10);
    CHECK(refused > 100);
    CHECK(s.depth() == stored);
    CHECK(s.drops() == refused);  // counted, in memory while nothing can be written
    CHECK(s.last_error().find("full") != std::string::npos);
    // Room again (the uploader removed some): the next store succeeds and persists the count.
    std::vector<std::uint64_t> sent;
    for (const auto& r : s.peek(20)) sent.push_back(r.seq);
    s.remove(sent);
    CHECK(s.append(401, wire, 402, 1));
  }
  Spool again(dir, 100000, 64 * 1024);
  CHECK(again.drops() == refused);
  CHECK(again.next_seq() == 402);
  std::filesystem::remove_all(dir);
}
