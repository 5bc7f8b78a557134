// The table search with a hint from an earlier estimate of the same ride (SearchHint): the same
// estimate in fewer kernel rows, and a wrong hint caught by the search's check of its own fit.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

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
    c.hint = estimate::search_hint(e.speed_kmh, e.passengers, e.n_avg, e.poor_fit);
  }
  c.final_hinted = est.estimate(ride.back(), std::nullopt, std::nullopt, c.hint);
  c.final_alone = est.estimate(ride.back());
  return c;
}

// A ride of n passengers at kmh over length m of FRA class track, the sensor at x: its summaries
// as an agent sends them (every 20 s), the track's and the simulation's seeds from n.
struct RideCase {
  int n;
  double kmh, length;
  int track;
  double x;
};
std::vector<PsdSummary> summaries_of(const CarClass& car, const RideCase& c, std::uint64_t track_seed, std::uint64_t sim_seed) {
  return testing::simulated_ride_summaries(car, {c.length, c.track, static_cast<std::uint64_t>(c.n) + track_seed, c.kmh, c.n}, c.x,
                                           static_cast<std::uint64_t>(c.n) + sim_seed, 20);
}
}  // namespace

TEST_CASE("a hint gives its speed only from a spectrum that pins it, and its load", "[estimate][hint]") {
  CHECK_FALSE(estimate::search_hint(60, 80, 8, true));  // a poor fit
  CHECK_FALSE(estimate::search_hint(0, -1, 8, false));
  const auto first = estimate::search_hint(60, 80, 2, false);  // the first interim summary, 20 s in
  REQUIRE(first);
  CHECK(first->speed_kmh == 0);
  CHECK(first->passengers == 80);
  const auto h = estimate::search_hint(61.5, 0, estimate::kHintMinAverages, false);
  REQUIRE(h);
  CHECK(h->speed_kmh == 61.5);
  CHECK(h->passengers == 0);
}

TEST_CASE("a final summary searched from its interim summaries' speed: the same estimate, fewer rows", "[estimate][hint]") {
  for (const char* cls : {"metro-zhou2009", "metro-zhou2009-air"}) {
    const CarClass car = builtin_car_class(cls);
    const estimate::Estimator est(car);
    for (const RideCase c :
         {RideCase{10, 35, 1500, 4, 0.0}, RideCase{120, 62, 2200, 5, 0.0}, RideCase{230, 85, 2600, 3, 8.75}, RideCase{70, 80, 900, 4, 0.0}}) {
      const auto ride = summaries_of(car, c, 11, 500);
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

TEST_CASE("a load hint: one first coarse scan, the same estimate", "[estimate][hint]") {
  // 40 s into fast rides the spectrum is still of the whole ride so far (six averages); the one
  // 20 s in (two averages) pins no speed, so its hint is its load only.
  for (const char* cls : {"metro-zhou2009", "metro-zhou2009-air"}) {
    const CarClass car = builtin_car_class(cls);
    const estimate::Estimator est(car);
    for (const RideCase c : {RideCase{15, 84, 1300, 4, 0.0}, RideCase{140, 78, 1100, 5, 0.0}, RideCase{220, 88, 1400, 3, 8.75}}) {
      const auto ride = summaries_of(car, c, 31, 700);
      REQUIRE(ride.size() >= 3);
      REQUIRE_FALSE(ride[1].final);
      REQUIRE_FALSE(ride[1].cruise_only);
      const auto first = est.estimate(ride[0]);
      const auto hint = estimate::search_hint(first.speed_kmh, first.passengers, first.n_avg, first.poor_fit);
      REQUIRE(hint);
      REQUIRE(hint->speed_kmh == 0);
      const auto hinted = est.estimate(ride[1], std::nullopt, std::nullopt, hint);
      const auto alone = est.estimate(ride[1]);
      INFO(cls << " truth " << c.n << " at " << c.kmh << " km/h: 20 s in " << first.passengers << "; 40 s in hinted " << hinted.passengers
               << " at " << hinted.speed_kmh << " km/h (" << hinted.work.fine_rows << " fine + " << hinted.work.coarse_rows
               << " coarse rows), alone " << alone.passengers << " at " << alone.speed_kmh << " km/h (" << alone.work.fine_rows << " + "
               << alone.work.coarse_rows << ")");
      CHECK(hinted.work.load_hinted == 1);
      CHECK(hinted.work.hinted == 0);
      CHECK(alone.work.load_hinted == 0);
      CHECK(hinted.passengers == Approx(alone.passengers).margin(1e-6));
      CHECK(hinted.speed_kmh == Approx(alone.speed_kmh).margin(1e-6));
      // The interval takes in the other speed modes the search found (search_terms.hpp), and one
      // scan finds fewer of them than three: its ends may differ in the last hundredths.
      CHECK(hinted.passengers_low == Approx(alone.passengers_low).margin(0.1));
      CHECK(hinted.passengers_high == Approx(alone.passengers_high).margin(0.1));
      CHECK(hinted.work.coarse_rows * 3 < alone.work.coarse_rows * 2);
      CHECK(hinted.work.fine_rows + hinted.work.coarse_rows / 2 < alone.work.fine_rows + alone.work.coarse_rows / 2);
    }
  }
}

TEST_CASE("a load hint far off still finds the estimate", "[estimate][hint]") {
  const CarClass car = builtin_car_class("metro-zhou2009");
  const estimate::Estimator est(car);
  const auto ride = testing::simulated_ride_summaries(car, {1300, 4, 41, 85, 6}, 0.0, 42, 20);
  REQUIRE(ride.size() >= 3);
  REQUIRE_FALSE(ride[1].cruise_only);
  const auto alone = est.estimate(ride[1]);
  for (const double wrong_load : {150.0, 290.0}) {
    estimate::SearchHint h;
    h.passengers = wrong_load;
    const auto wrong = est.estimate(ride[1], std::nullopt, std::nullopt, h);
    INFO("truth 6 at 85 km/h: alone " << alone.passengers << " at " << alone.speed_kmh << " km/h; hinted " << wrong_load << ": "
                                      << wrong.passengers << " at " << wrong.speed_kmh << " km/h");
    CHECK(wrong.work.load_hinted == 1);
    CHECK(wrong.speed_kmh == Approx(alone.speed_kmh).margin(0.5));
    CHECK(wrong.passengers == Approx(alone.passengers).margin(1.0));
  }
  // Load hints off (EstimatorOptions::hint_load_scan false): the search is the one without.
  estimate::EstimatorOptions off;
  off.hint_load_scan = false;
  const estimate::Estimator unhinted(car, off);
  estimate::SearchHint h;
  h.passengers = 150;
  const auto e = unhinted.estimate(ride[1], std::nullopt, std::nullopt, h);
  CHECK(e.work.load_hinted == 0);
  CHECK(e.passengers == Approx(alone.passengers).margin(1e-9));
}

TEST_CASE("a load hint far from the fit: the fixed scans too", "[estimate][hint]") {
  // A ride's first interim summary (two averages) hinted with a load far from its own, as the
  // previous ride's gives it where the car emptied or filled at the stop: the one scan at that
  // load ranks a wrong speed first on these rides; the fixed scans, made when the fit ends over
  // load_hint_recheck_passengers from the hint, find the unhinted estimate again.
  const CarClass car = builtin_car_class("metro-zhou2009");
  const estimate::Estimator est(car);
  estimate::EstimatorOptions no_recheck;
  no_recheck.load_hint_recheck_passengers = 0;
  const estimate::Estimator once(car, no_recheck);
  struct Far {
    std::uint64_t seed;
    int n;
    double kmh, hint;
  };
  for (const Far& f : {Far{12, 194, 66, 10}, Far{31, 147, 73, 10}, Far{37, 119, 31, 240}}) {
    const auto ride = testing::simulated_ride_summaries(car, {1500, 4, f.seed, f.kmh, f.n}, 0.0, f.seed + 100, 20);
    REQUIRE(!ride.empty());
    REQUIRE_FALSE(ride[0].final);
    REQUIRE(ride[0].n_avg < estimate::kHintMinAverages);
    const auto alone = est.estimate(ride[0]);
    estimate::SearchHint h;
    h.passengers = f.hint;
    const auto one_scan = once.estimate(ride[0], std::nullopt, std::nullopt, h);
    const auto rechecked = est.estimate(ride[0], std::nullopt, std::nullopt, h);
    INFO("truth " << f.n << " at " << f.kmh << " km/h, hint " << f.hint << ": alone " << alone.passengers << " at " << alone.speed_kmh
                  << ", one scan " << one_scan.passengers << " at " << one_scan.speed_kmh << ", rechecked " << rechecked.passengers << " at "
                  << rechecked.speed_kmh);
    CHECK(one_scan.work.load_hint_rechecks == 0);
    CHECK(std::fabs(one_scan.passengers - alone.passengers) > 10);  // (what the recheck is for)
    CHECK(rechecked.work.load_hinted == 1);
    CHECK(rechecked.work.load_hint_rechecks == 1);
    CHECK(rechecked.passengers == Approx(alone.passengers).margin(1.0));
    CHECK(rechecked.speed_kmh == Approx(alone.speed_kmh).margin(0.5));
    // A hint near the ride's load: one scan, no recheck.
    h.passengers = f.n + 10;
    const auto near = est.estimate(ride[0], std::nullopt, std::nullopt, h);
    CHECK(near.work.load_hint_rechecks == 0);
    CHECK(near.work.fine_rows + near.work.coarse_rows < rechecked.work.fine_rows + rechecked.work.coarse_rows);
  }
}
