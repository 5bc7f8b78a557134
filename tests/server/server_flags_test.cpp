// paxsense-server's flags: the retention ages and their defaults, the previous ride's hint (parse_server_flags).
#include "server/server_flags.hpp"

#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "common/util/flags.hpp"

using namespace paxsense;
using namespace paxsense::server;

namespace {
std::unique_ptr<ServerConfig> parse(std::vector<std::string> args) {
  args.insert(args.begin(), {"paxsense-server", "--insecure-http"});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return parse_server_flags(static_cast<int>(argv.size()), argv.data());
}
}  // namespace

TEST_CASE("interim summaries' estimates are kept as long as the raw summaries unless told otherwise", "[flags]") {
  auto c = parse({});
  CHECK(c->retention_days == 90);
  CHECK(c->interim_estimate_days == 90);
  c = parse({"--retention-days", "30"});
  CHECK(c->retention_days == 30);
  CHECK(c->interim_estimate_days == 30);
  c = parse({"--retention-days", "30", "--interim-estimate-days", "7"});
  CHECK(c->retention_days == 30);
  CHECK(c->interim_estimate_days == 7);
  c = parse({"--interim-estimate-days", "365"});  // longer than the summaries: allowed, they are apart
  CHECK(c->interim_estimate_days == 365);
  CHECK(c->retention_days == 90);
}

TEST_CASE("a retention age out of range is refused with the flag's name", "[flags]") {
  for (const char* bad : {"0", "-3", "36501"})
    CHECK_THROWS_WITH(parse({"--interim-estimate-days", bad}), "--interim-estimate-days must be 1-36500");
  CHECK_THROWS_WITH(parse({"--interim-estimate-days", "a week"}), Catch::Contains("must be an integer"));
  CHECK_THROWS_WITH(parse({"--retention-days", "0"}), "--retention-days must be 1-36500");
}

TEST_CASE("a ride's first summary is searched from the previous ride's load unless told otherwise", "[flags]") {
  CHECK(parse({})->previous_ride_hint);
  CHECK_FALSE(parse({"--no-previous-ride-hint"})->previous_ride_hint);
}
