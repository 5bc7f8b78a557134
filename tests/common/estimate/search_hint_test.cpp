// The table search with a hint from an earlier estimate of the same ride (SearchHint): the same
// estimate in fewer kernel rows, and a wrong hint caught by the search's check of its own fit.
#include <catch2/catch.hpp>
#include <cmath>
#include <optional>

#include "common/estimate/estimator.hpp"
#include "support/simulated_ride.hpp"

using namespace paxsense;

namespace {
// A ride's summaries in the order an agent sends them (interim ones every 20 s, the final last),
// and the hint each summary's estimate gives the next, as EstimationService chains them.
struct Chained {
  estimate::Estimate final_hinted, final_alone;
  std::optional<estimate::SearchHint> hint;  // the one the final summary was searched with
};
Chained chain(const estimate::Estimator& est, const std::vector<PsdSummary>& ride) {
  Chained c;
  for (const PsdSummary& s : ride) {
    if (s.final) break;
    const auto e = est.estimate(s, std::nullopt, std::nullopt, c.hint);
    c.hint = estimate::search_hint(e.speed_kmh, e.n_avg, e.poor_fit);
  }
  c.final_hinted = est.estimate(ride.back(), std::nullopt, std::nullopt, c.hint);
  c.final_alone = est.estimate(ride.back());
  return c;
}
}  // namespace

TEST_CASE("a hint gives only from a spectrum that pins the speed", "[estimate][hint]") {
  CHECK_FALSE(estimate::search_hint(60, 2, false));  // the first interim summary, 20 s in
  CHECK_FALSE(estimate::search_hint(60, 8, true));   // a poor fit
  CHECK_FALSE(estimate::search_hint(0, 8, false));
  const auto h = estimate::search_hint(61.5, estimate::kHintMinAverages, false);
  REQUIRE(h);
  CHECK(h->speed_kmh == 61.5);
}

TEST_CASE("a final summary searched from its interim summaries' speed: the same estimate, fewer rows", "[estimate][hint]") {
  for (const char* cls : {"metro-zhou2009", "metro-zhou2009-air"}) {
    const CarClass car = builtin_car_class(cls);
    const estimate::Estimator est(car);
    struct Case {
      int n;
      double kmh, length;
      int track;
      double x;
    };
    for (const Case c : {Case{10, 35, 1500, 4, 0.0}, Case{120, 62, 2200, 5, 0.0}, Case{230, 85, 2600, 3, 8.75}, Case{70, 80, 900, 4, 0.0}}) {
      const auto ride = testing::simulated_ride_summaries(car, {c.length, c.track, static_cast<std::uint64_t>(c.n + 11), c.kmh, c.n}, c.x,
                                                          static_cast<std::uint64_t>(c.n + 500), 20);
      REQUIRE(ride.size() >= 3);
      REQUIRE(ride.back().final);
      const Chained r = chain(est, ride);
      INFO(cls << " truth " << c.n << " at " << c.kmh << " km/h, " << c.length << " m: hinted " << r.final_hinted.passengers << " at "
               << r.final_hinted.speed_kmh << " km/h (" << r.final_hinted.work.fine_rows << " fine + " << r.final_hinted.work.coarse_rows
               << " coarse rows), alone " << r.final_alone.passengers << " at " << r.final_alone.speed_kmh << " km/h ("
               << r.final_alone.work.fine_rows << " + " << r.final_alone.work.coarse_rows << ")");
      REQUIRE(r.hint);
      CHECK(r.final_hinted.work.hinted == 1);
      CHECK(r.final_alone.work.hinted == 0);
      CHECK(r.final_hinted.passengers == Approx(r.final_alone.passengers).margin(1e-6));
      CHECK(r.final_hinted.passengers_low == Approx(r.final_alone.passengers_low).margin(1e-6));
      CHECK(r.final_hinted.passengers_high == Approx(r.final_alone.passengers_high).margin(1e-6));
      CHECK(r.final_hinted.speed_kmh == Approx(r.final_alone.speed_kmh).margin(1e-6));
      // The first scans cover 17 of the table's coarse speeds instead of all of them.
      CHECK(r.final_hinted.work.coarse_rows * 2 < r.final_alone.work.coarse_rows);
      CHECK(r.final_hinted.work.fine_rows + r.final_hinted.work.coarse_rows / 2 < r.final_alone.work.fine_rows + r.final_alone.work.coarse_rows / 2);
    }
  }
}

TEST_CASE("a hint far from the ride's speed is caught by the search's check of its own fit", "[estimate][hint]") {
  const CarClass car = builtin_car_class("metro-zhou2009");
  const estimate::Estimator est(car);
  for (const double kmh : {40.0, 85.0}) {
    const PsdSummary s = testing::simulated_ride_summary(car, {2000, 4, 77, kmh, 90}, 0.0, 78);
    REQUIRE(s.cruise_only);
    const auto alone = est.estimate(s);
    const auto wrong = est.estimate(s, std::nullopt, std::nullopt, estimate::SearchHint{kmh < 60 ? kmh + 40 : kmh - 40});
    INFO("truth 90 at " << kmh << " km/h: alone " << alone.passengers << " at " << alone.speed_kmh << " km/h; hinted wrongly "
                        << wrong.passengers << " at " << wrong.speed_kmh << " km/h, deviance " << wrong.deviance_per_bin);
    CHECK(wrong.work.hinted == 1);
    CHECK(wrong.work.wide_searches == 1);
    CHECK(wrong.speed_kmh == Approx(alone.speed_kmh).margin(0.5));
    CHECK(wrong.passengers == Approx(alone.passengers).margin(1.0));
    CHECK_FALSE(wrong.poor_fit);
  }
  // Hints off (EstimatorOptions::hint_speed_cells 0): the search is the one without.
  estimate::EstimatorOptions off;
  off.hint_speed_cells = 0;
  const estimate::Estimator unhinted(car, off);
  const PsdSummary s = testing::simulated_ride_summary(car, {2000, 4, 5, 60, 40}, 0.0, 6);
  const auto e = unhinted.estimate(s, std::nullopt, std::nullopt, estimate::SearchHint{30});
  CHECK(e.work.hinted == 0);
  CHECK(e.passengers == Approx(est.estimate(s).passengers).margin(1e-9));
}
