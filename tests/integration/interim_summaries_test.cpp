// Interim summaries against a real server: kept with --keep-interim-summaries, deleted by the
// sweep once their ride's final summary is stored (here the pass at start), their estimates kept.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <map>
#include <string>

#include "common/summary/codec.hpp"
#include "support/flat_summary.hpp"
#include "integration/server_fixture.hpp"

using namespace paxsense;
using namespace paxsense::testing;
using nlohmann::json;

namespace {
std::string wire(const std::string& dev, const std::string& car, std::uint64_t seq, std::uint32_t ride, bool final) {
  PsdSummary s = flat_summary(dev, car, seq, 2e-4);
  s.ride_seq = ride;
  s.final = final;
  s.ride_start_ms = 1796000000000 + ride * 1000000LL;  // shared by the ride's summaries
  s.ride_end_ms = s.ride_start_ms + 60000;
  const auto w = encode_summary(s);
  return {w.begin(), w.end()};
}
}  // namespace

TEST_CASE("interim summaries are deleted once their ride's final summary is stored, unless kept", "[integration][api]") {
  ServerFixture srv("interims", {"--keep-interim-summaries"});
  const std::map<std::string, std::string> admin{{"Authorization", "Bearer " + srv.admin_key()}};
  auto [dev, tok] = srv.provision("car-i");
  const std::map<std::string, std::string> device{{"Authorization", "Bearer " + tok}};
  {
    auto c = srv.client();
    // Ride 1 as an agent sends it while the car moves: two interims, then the final; ride 2 under way.
    for (const auto& [seq, ride, final] : {std::tuple{1, 1, false}, {2, 1, false}, {3, 1, true}, {4, 2, false}})
      REQUIRE(c->request("POST", "/api/v1/summaries", wire(dev, "car-i", seq, ride, final), kSummaryContentType, device).status == 200);
    for (int seq = 1; seq <= 4; ++seq) CHECK(c->get("/api/v1/cars/car-i/summaries/" + std::to_string(seq), admin).status == 200);
    const std::string m = c->get("/metrics").body;
    CHECK(metric_value(m, "paxsense_interim_summaries_deleted_total") == 0);
    CHECK(metric_value(m, "paxsense_summaries_stored") == 4);
  }
  srv.stop();

  // Without the flag, the pass at start deletes ride 1's interims.
  ServerFixture again("interims-restart", {}, srv.dir());
  auto c = again.client();
  CHECK(wait_for_metric(*c, "paxsense_interim_summaries_deleted_total", 2, std::chrono::seconds(15)) == 2);
  CHECK(metric_value(c->get("/metrics").body, "paxsense_summaries_stored") == 2);
  auto r = c->get("/api/v1/cars/car-i/summaries/1", admin);
  CHECK(r.status == 404);
  CHECK(json::parse(r.body)["error"]["message"].get<std::string>().find("was an interim summary of ride 1, deleted once the ride's final summary was stored") !=
        std::string::npos);
  CHECK(c->get("/api/v1/cars/car-i/summaries/3", admin).status == 200);
  CHECK(c->get("/api/v1/cars/car-i/summaries/4", admin).status == 200);  // its ride's final summary has not come
  r = c->get("/api/v1/cars/car-i/summaries/99", admin);
  CHECK(r.status == 404);
  CHECK(json::parse(r.body)["error"]["message"] == "no summary 99 for car 'car-i'");
  // The interims' estimates stay, and so does their fit's 404 reason.
  const json est = json::parse(c->get("/api/v1/cars/car-i/estimates?limit=10", admin).body)["estimates"];
  CHECK(est.size() == 4);
  // One a ride with final=true: ride 1's.
  const json finals = json::parse(c->get("/api/v1/cars/car-i/estimates?final=true&limit=10", admin).body)["estimates"];
  REQUIRE(finals.size() == 1);
  CHECK(finals[0]["seq"] == 3);
  CHECK(json::parse(c->get("/api/v1/cars/car-i/estimates?final=false", admin).body)["estimates"].size() == 4);
  CHECK(c->get("/api/v1/cars/car-i/estimates?final=yes", admin).status == 400);
  r = c->get("/api/v1/cars/car-i/fit?seq=2", admin);
  CHECK(r.status == 404);
  CHECK(json::parse(r.body)["error"]["message"].get<std::string>().find("interim summary of ride 1") != std::string::npos);
  // An agent sending a deleted interim again (a lost response) gets "duplicate", as before.
  r = c->request("POST", "/api/v1/summaries", wire(dev, "car-i", 2, 1, false), kSummaryContentType, device);
  REQUIRE(r.status == 200);
  CHECK(json::parse(r.body)["results"][0]["status"] == "duplicate");
  CHECK(c->get("/api/v1/cars/car-i/summaries/2", admin).status == 404);
}
