// The estimator tables of a stored fleet, built when the server starts, within its cache.
#include <catch2/catch.hpp>

#include <chrono>
#include <string>
#include <vector>

#include "common/summary/codec.hpp"
#include "support/flat_summary.hpp"
#include "integration/server_fixture.hpp"

using namespace paxsense;
using namespace paxsense::testing;

namespace {
std::string wire_of(const std::string& dev, const std::string& car, std::uint64_t seq) {
  return testing::flat_summary_wire(dev, car, seq, 2e-4);
}
}  // namespace

TEST_CASE("a restarted server builds its stored fleet's estimator tables before any upload", "[integration][api]") {
  ServerFixture srv("warm");
  {
    auto [dev, tok] = srv.provision("car-w");
    auto c = srv.client();
    CHECK(metric_value(c->get("/metrics").body, "paxsense_estimator_table_builds_total") == 0);  // an empty fleet warms nothing
    REQUIRE(c->request("POST", "/api/v1/summaries", wire_of(dev, "car-w", 1), kSummaryContentType, {{"Authorization", "Bearer " + tok}})
                .status == 200);
    CHECK(metric_value(c->get("/metrics").body, "paxsense_estimator_table_builds_total") == 1);  // built by the upload
  }
  srv.stop();
  // On the same database, with no upload: the table is built at start.
  ServerFixture again("warm-restart", {}, srv.dir());
  auto c = again.client();
  CHECK(wait_for_metric(*c, "paxsense_estimator_table_builds_total", 1) == 1);
  wait_until(std::chrono::seconds(30), [&] { return again.process().log().find("estimator tables warmed from 1 stored car") != std::string::npos; });
  CHECK(again.process().log().find("estimator tables warmed from 1 stored car (one per class, calibration and sensor position): 1 built, ") != std::string::npos);
}

TEST_CASE("the table warm-up stops once the fleet's tables do not fit the cache", "[integration][api]") {
  // Three cars with the sensor at three positions need three tables of about 66 MiB; a 100 MB
  // cache holds one. Warming the second drops the first, and the warm-up stops there.
  const std::vector<std::string> flags{"--estimator-cache-mb", "100"};
  const auto builds = [](net::HttpClient& c) { return metric_value(c.get("/metrics").body, "paxsense_estimator_table_builds_total"); };
  ServerFixture srv("warmfull", flags);
  {
    auto c = srv.client();
    const double positions[] = {0.0, 4.0, -4.0};
    for (int i = 0; i < 3; ++i) {
      const std::string car = "car-p" + std::to_string(i);
      auto [dev, tok] = srv.provision(car);
      PsdSummary s = testing::flat_summary(dev, car, 1, 2e-4);
      s.position_m = static_cast<float>(positions[i]);
      const auto wire = encode_summary(s);
      REQUIRE(c->request("POST", "/api/v1/summaries", std::string(wire.begin(), wire.end()), kSummaryContentType,
                         {{"Authorization", "Bearer " + tok}})
                  .status == 200);
    }
    CHECK(builds(*c) == 3);
  }
  srv.stop();
  ServerFixture again("warmfull-restart", flags, srv.dir());
  wait_until(std::chrono::seconds(30), [&] { return again.process().log().find("warm-up stopped") != std::string::npos; });
  INFO(again.process().log());
  CHECK(again.process().log().find("estimator table warm-up stopped after 2 cars: the fleet needs more tables than --estimator-cache-mb holds") !=
        std::string::npos);
  auto c = again.client();
  CHECK(builds(*c) == 2);
}
