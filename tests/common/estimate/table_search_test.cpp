// The table search (common/estimate/table_search.hpp): against the exact search, its wide
// search, its shortcuts on spectra of few averages, the speeds it searches and its reuse of
// buffers from one estimate to the next.
#include "common/estimate/estimator.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <thread>

#include "common/estimate/speed_table.hpp"
#include "support/searches.hpp"
#include "support/simulated_ride.hpp"

using namespace paxsense;
using testing::ride_summary;
using testing::Searches;

TEST_CASE("table search agrees with the exact search", "[estimate]") {
  const CarClass car = builtin_car_class("metro-zhou2009");
  const Searches searches(car);
  const estimate::Estimator &table = searches.table, &exact = searches.exact;
  struct Case {
    int n;
    double kmh;
    int track;
    double x;
    double length;
  };
  // Long rides (cruise spectra), a bogie mount, and a short ride whose spectrum is of the whole
  // ride (traction and braking ramps modelled).
  for (const Case c : {Case{30, 45, 5, 0.0, 1800}, Case{160, 80, 4, 0.0, 1800}, Case{100, 35, 6, 8.75, 1800}, Case{200, 60, 3, 0.0, 420}}) {
    const PsdSummary s = testing::simulated_ride_summary(car, {c.length, c.track, static_cast<std::uint64_t>(c.n), c.kmh, c.n}, c.x,
                                                         static_cast<std::uint64_t>(c.n + 50));
    const auto t = table.estimate(s), x = exact.estimate(s);
    INFO("truth " << c.n << " at " << c.kmh << " km/h, cruise_only " << s.cruise_only << ": table " << t.passengers << " ["
                  << t.passengers_low << ", " << t.passengers_high << "] at " << t.speed_kmh << " km/h; exact " << x.passengers << " ["
                  << x.passengers_low << ", " << x.passengers_high << "] at " << x.speed_kmh << " km/h");
    CHECK(std::fabs(t.passengers - x.passengers) <= 2.0);
    CHECK(std::fabs(t.speed_kmh - x.speed_kmh) <= 0.5);
    CHECK(std::fabs(t.passengers_low - x.passengers_low) <= 2.5);
    CHECK(std::fabs(t.passengers_high - x.passengers_high) <= 2.5);
    // Same model for cruise spectra, so the same optimum; for a whole ride the table takes the
    // ramps at the nearest coarse speed, a slightly different model.
    if (s.cruise_only) CHECK(t.neg_log_likelihood == Approx(x.neg_log_likelihood).margin(3.0));
    if (c.length < 1000) CHECK_FALSE(s.cruise_only);
    // The work count: the coarse scan evaluates three loads at every coarse speed, the fine phases
    // at least the candidate's load scan and the profile's three speeds; the exact search none.
    const auto& tbl = *estimate::get_speed_table(car, estimate::bank_key(car, s, table.options()), table.options().min_speed_kmh / 3.6,
                                                 table.options().max_speed_kmh / 3.6, table.options().table_phase_step_rad);
    CHECK(t.work.coarse_rows >= 3 * tbl.coarse_speeds());
    CHECK(t.work.fine_rows >= 10);
    CHECK(x.work.fine_rows + x.work.coarse_rows == 0);
  }
}

TEST_CASE("whole rides: the table search finds a speed its first scans rank low", "[estimate]") {
  // Two rides of estimator_accuracy (a calibrated car's on the default seed, a model-known one on
  // seed 2), simulated again as their class, where the table search ended at another speed mode
  // than the exact search, 25 and 10 passengers off: an empty car whose speed the scan at 50
  // passengers ranked third, and a full one whose speed cell's refinement wandered to a
  // neighbouring minimum. Both are caught by the scan at the fitted load.
  const CarClass car = builtin_car_class("metro-zhou2009-air");
  const Searches searches(car);
  const estimate::Estimator &table = searches.table, &exact = searches.exact;
  struct Case {
    int n;
    double kmh, length;
    int track;
    std::uint64_t track_seed, sim_seed;
  };
  for (const Case c : {Case{6, 81.777658533202853, 978, 5, 8362556142322990471ULL, 8700840374332759730ULL},
                       Case{179, 85.29302077402555, 789, 6, 13420473815037720386ULL, 3676628225971393922ULL}}) {
    const PsdSummary s = testing::simulated_ride_summary(car, {c.length, c.track, c.track_seed, c.kmh, c.n}, 0.0, c.sim_seed);
    REQUIRE_FALSE(s.cruise_only);
    const auto t = table.estimate(s), x = exact.estimate(s);
    INFO("truth " << c.n << " at " << c.kmh << " km/h: table " << t.passengers << " at " << t.speed_kmh << " km/h, -l "
                  << t.neg_log_likelihood << "; exact " << x.passengers << " at " << x.speed_kmh << " km/h, -l " << x.neg_log_likelihood);
    CHECK(std::fabs(t.speed_kmh - x.speed_kmh) <= 0.5);
    CHECK(std::fabs(t.passengers - x.passengers) <= 2.0);
    CHECK(t.neg_log_likelihood <= x.neg_log_likelihood + 3.0);
  }
}

TEST_CASE("a fit far worse than the model's scatter sends the table search wider", "[estimate]") {
  // Rides of estimator_accuracy 3840 0 10 4242 (model known), simulated again as their class,
  // where the three first coarse scans ranked the true speed low and the table search ended far
  // from the exact search's optimum: two near-empty cars (a cruise at 89 km/h estimated as 63.6
  // passengers at 38 km/h, −ℓ 1 117 above the optimum; one at 35 km/h as 18.3) and a whole ride
  // of 116 passengers at 67 km/h (84.7 at 77 km/h, −ℓ 68 above). Their deviance, 23, 29 and 3.6
  // per bin, calls for the wide search, which finds the optimum; without it they miss.
  struct Case {
    const char* car;
    int n;
    double kmh, length;
    int track;
    std::uint64_t track_seed, sim_seed;
  };
  for (const Case c : {Case{"metro-zhou2009-air", 5, 89.143084126444464, 2724, 6, 896022587383271757ULL, 4079854122575973429ULL},
                       Case{"metro-zhou2009", 3, 34.895989271792118, 2542, 6, 12175545330664335115ULL, 16318658200275817280ULL},
                       Case{"metro-zhou2009", 116, 67.071014520256711, 683, 4, 13203973618536815058ULL, 1535375215207171545ULL}}) {
    const CarClass car = builtin_car_class(c.car);
    const Searches searches(car);
    estimate::EstimatorOptions narrow_options;
    narrow_options.wide_search_deviance = 0;
    const estimate::Estimator narrow(car, narrow_options);
    const PsdSummary s = testing::simulated_ride_summary(car, {c.length, c.track, c.track_seed, c.kmh, c.n}, 0.0, c.sim_seed);
    const auto t = searches.table.estimate(s), x = searches.exact.estimate(s), w = narrow.estimate(s);
    INFO(c.car << " truth " << c.n << " at " << c.kmh << " km/h, cruise_only " << s.cruise_only << ": table " << t.passengers << " at "
               << t.speed_kmh << " km/h, -l " << t.neg_log_likelihood << "; exact " << x.passengers << " at " << x.speed_kmh << " km/h, -l "
               << x.neg_log_likelihood << "; without the wide search " << w.passengers << " at " << w.speed_kmh << " km/h, -l "
               << w.neg_log_likelihood);
    CHECK(s.cruise_only == (c.length > 1000));
    CHECK(t.work.wide_searches == 1);
    CHECK(std::fabs(t.speed_kmh - x.speed_kmh) <= 0.5);
    CHECK(std::fabs(t.passengers - x.passengers) <= 2.0);
    CHECK(t.neg_log_likelihood <= x.neg_log_likelihood + 3.0);
    // The rides still need it (else this case tests nothing of it).
    CHECK(w.work.wide_searches == 0);
    CHECK(w.neg_log_likelihood > x.neg_log_likelihood + 50.0);
  }
}

TEST_CASE("an interim summary's wide search is of the ride so far, even when a braking fit was kept", "[estimate]") {
  // A ride of estimator_accuracy 960 0 (PAXSENSE_ACCURACY_INTERIM=40, model known): a car of 2
  // passengers at 84 km/h, 40 s into the ride (six Welch averages of the ride so far: the traction
  // ramp and the cruise). The first scans missed its speed; the braking fit (step 2c), whose speeds
  // end at its peak a·T/2 = 72 km/h, fitted better than that miss and was kept, and the wide search
  // that the poor fit called for (3.44 per bin) ran in the braking model: 30.3 passengers [20.0,
  // 40.3] at 65.6 km/h. The exact search gives 0.0.
  const CarClass car = builtin_car_class("metro-zhou2009");
  const int n = 2;
  const double kmh = 84.190307640144013;
  const auto all = testing::simulated_ride_summaries(car, {2004, 5, 4513537435541357388ULL, kmh, n}, 0.0, 4488101729711534714ULL, 40);
  const auto at40 = std::find_if(all.begin(), all.end(), [](const PsdSummary& s) { return !s.final; });
  REQUIRE(at40 != all.end());
  REQUIRE(at40->ride_end_ms - at40->ride_start_ms == 40000);
  REQUIRE_FALSE(at40->cruise_only);
  const estimate::Estimator est(car);
  const auto e = est.estimate(*at40);
  INFO("truth " << n << " at " << kmh << " km/h: " << e.passengers << " [" << e.passengers_low << ", " << e.passengers_high << "] at "
                << e.speed_kmh << " km/h, ramps " << e.ramps << ", wide searches " << e.work.wide_searches << ", deviance "
                << e.deviance_per_bin);
  CHECK(e.work.braking_searches == 1);
  CHECK(e.work.wide_searches == 1);  // (the case still needs the wide search, else it tests nothing of it)
  CHECK(e.ramps == 1);               // the ride so far, at its cruise speed
  CHECK(std::fabs(e.speed_kmh - kmh) <= 2.0);
  CHECK(e.passengers_low <= n);
  CHECK(e.passengers_high >= n);
  CHECK(e.passengers <= 8.0);
  CHECK(e.deviance_per_bin < 2.5);
}

TEST_CASE("rides the model fits do not take the wide search", "[estimate]") {
  const CarClass car = builtin_car_class("metro-zhou2009");
  const estimate::Estimator est(car);
  for (const int n : {0, 60, 150, 240}) {
    for (const double length : {1800.0, 450.0}) {
      const PsdSummary s = testing::simulated_ride_summary(car, {length, 4, static_cast<std::uint64_t>(n + 3), 60, n}, 0.0, static_cast<std::uint64_t>(n + 90));
      const auto e = est.estimate(s);
      INFO("truth " << n << ", " << length << " m: " << e.passengers << " at " << e.speed_kmh << " km/h");
      CHECK(std::fabs(e.passengers - n) <= 12);
      CHECK(e.work.wide_searches == 0);
      CHECK(e.deviance_per_bin > 0.5);
      CHECK(e.deviance_per_bin < (s.cruise_only ? 2.0 : 3.0));
      CHECK_FALSE(e.poor_fit);
    }
  }
}

TEST_CASE("a spectrum of two Welch averages is searched in fewer rows, to the full search's estimate", "[estimate]") {
  // Spectra of at most few_segments averages (a ride's first interim summary) take the table
  // search's shortcuts: coarse scans at every second coarse speed, cells kept on their first
  // step, no load scan per candidate, the profile walked at a wider stride. With few_segments 0
  // the same summaries take the full search. The shortcuts must cost a fraction of its rows and
  // land within its interval (two averages leave intervals 40-60 passengers wide).
  const CarClass car = builtin_car_class("metro-zhou2009");
  estimate::EstimatorOptions full_opt;
  full_opt.few_segments = 0;
  const estimate::Estimator shipped(car), full(car, full_opt);
  double rows_shipped = 0, rows_full = 0, coarse_shipped = 0, coarse_full = 0, diff = 0;
  int rides = 0;
  for (const int n : {30, 100, 170, 240})
    for (const double kmh : {45.0, 75.0}) {
      const auto seed = static_cast<std::uint64_t>(n * 10 + kmh) + 7;
      const auto all = testing::simulated_ride_summaries(car, {1500, 3 + n % 4, seed, kmh, n}, 0.0, seed + 1, 20);
      REQUIRE_FALSE(all.empty());
      const PsdSummary& s = all.front();
      REQUIRE_FALSE(s.final);
      REQUIRE(s.n_avg <= shipped.options().few_segments);
      const auto a = shipped.estimate(s), b = full.estimate(s);
      INFO("truth " << n << " at " << kmh << " km/h: shortcuts " << a.passengers << " [" << a.passengers_low << ", " << a.passengers_high << "] in "
                    << a.work.fine_rows << " + " << a.work.coarse_rows << " rows; full search " << b.passengers << " [" << b.passengers_low << ", "
                    << b.passengers_high << "] in " << b.work.fine_rows << " + " << b.work.coarse_rows);
      CHECK(a.passengers >= b.passengers_low);
      CHECK(a.passengers <= b.passengers_high);
      rows_shipped += a.work.fine_rows + 0.5 * a.work.coarse_rows, rows_full += b.work.fine_rows + 0.5 * b.work.coarse_rows;
      coarse_shipped += a.work.coarse_rows, coarse_full += b.work.coarse_rows;
      diff += std::fabs(a.passengers - b.passengers), ++rides;
    }
  INFO("rows (fine + coarse/2) " << rows_shipped / rides << " against " << rows_full / rides << "; coarse " << coarse_shipped / rides << " against "
                                 << coarse_full / rides << "; mean |difference| " << diff / rides << " passengers");
  CHECK(coarse_shipped < 0.6 * coarse_full);
  CHECK(rows_shipped < 0.8 * rows_full);
  CHECK(diff / rides < 6.0);
}

TEST_CASE("an interim estimate's speed lies within the reach of the model kept", "[estimate]") {
  // 20 s into a ride, the ride so far reaches at most a·T = 72 km/h, and a braking ride a·T/2 =
  // 36 km/h (speeds above give the same triangular profile). With two segments the braking fit
  // is kept for about one in five of the benchmark's rides (docs/accuracy.md).
  const CarClass car = builtin_car_class("metro-zhou2009");
  const estimate::Estimator est(car);
  const double a_kmh = 3.6 * est.options().ramp_accel_mps2;
  int braking = 0, rides = 0;
  for (const int n : {20, 90, 160, 230})
    for (const double kmh : {35.0, 50.0, 65.0, 80.0}) {
    const auto seed = static_cast<std::uint64_t>(n * 100 + kmh);
    const auto all = testing::simulated_ride_summaries(car, {1800, 3 + n % 4, seed, kmh, n}, n > 100 ? car.bogie_half_distance_m : 0.0, seed + 1, 20);
    REQUIRE_FALSE(all.empty());
    const PsdSummary& s = all.front();
    REQUIRE_FALSE(s.final);
    REQUIRE_FALSE(s.cruise_only);
    const double t_s = 1e-3 * static_cast<double>(s.ride_end_ms - s.ride_start_ms);
    const auto e = est.estimate(s);
    INFO("truth " << n << ": " << e.passengers << " at " << e.speed_kmh << " km/h, ramps " << e.ramps);
    REQUIRE((e.ramps == 1 || e.ramps == 2));
    CHECK(e.speed_kmh <= a_kmh * t_s / e.ramps + 1.0);
    braking += e.ramps == 2, ++rides;
    }
  INFO("braking fit kept for " << braking << " of " << rides);
  CHECK(braking >= 1);
}

TEST_CASE("whole rides: cruise speeds beyond the ride's reach are not searched", "[estimate]") {
  // A ride of 527 m set to cruise at 73 km/h (46.5 s in all, 6 s of it at cruise). Every cruise
  // speed above a·T/2 = 84 km/h (ramps at 1 m/s²) gives the model of the same triangular profile,
  // and the coarse scans' plateau there, of values that differ in their last digits, made local
  // minima that took the refinements from the real ones: the search ended at 80 km/h and 52.9
  // passengers for 64. Short rides of estimator_bench's kind spent 18 % of their kernel rows on
  // that plateau.
  const CarClass car = builtin_car_class("metro-zhou2009");
  const Searches searches(car);
  const PsdSummary s = testing::simulated_ride_summary(car, {526.72351042202899, 4, 10997741858636686065ULL, 73.074341078940193, 64},
                                                       car.bogie_half_distance_m, 10997741858636686066ULL);
  REQUIRE_FALSE(s.cruise_only);
  const double peak_kmh = 3.6 * searches.table.options().ramp_accel_mps2 * 0.5e-3 * static_cast<double>(s.ride_end_ms - s.ride_start_ms);
  const auto t = searches.table.estimate(s), x = searches.exact.estimate(s);
  INFO("triangular peak " << peak_kmh << " km/h; table " << t.passengers << " [" << t.passengers_low << ", " << t.passengers_high << "] at "
                          << t.speed_kmh << " km/h, -l " << t.neg_log_likelihood << "; exact " << x.passengers << " at " << x.speed_kmh
                          << " km/h, -l " << x.neg_log_likelihood);
  CHECK(t.speed_kmh <= peak_kmh + 0.5);
  CHECK(std::fabs(t.passengers - 64) <= 4.0);
  CHECK(t.passengers_low <= 64);
  CHECK(t.passengers_high >= 64);
  CHECK(t.neg_log_likelihood <= x.neg_log_likelihood + 3.0);
}

TEST_CASE("an estimate does not depend on what was estimated before it", "[estimate]") {
  // The table search keeps the grid points it has evaluated, per thread, for the rest of one
  // estimate (TableFit::evaluated): nothing of one estimate may reach the next. The same ride,
  // estimated first, after other rides on the same thread, and on a fresh thread, gives the same
  // estimate to the last digit; whole-ride and cruise spectra alike.
  const CarClass car = builtin_car_class("metro-zhou2009");
  const estimate::Estimator est(car);
  const PsdSummary whole = testing::simulated_ride_summary(car, {526.72351042202899, 4, 10997741858636686065ULL, 73.074341078940193, 64},
                                                           car.bogie_half_distance_m, 10997741858636686066ULL);
  const PsdSummary cruise = ride_summary(car, 140, 62, 5, 0.0, 4242);
  REQUIRE_FALSE(whole.cruise_only);
  REQUIRE(cruise.cruise_only);
  auto same = [](const estimate::Estimate& a, const estimate::Estimate& b) {
    CHECK(a.passengers == b.passengers);
    CHECK(a.passengers_low == b.passengers_low);
    CHECK(a.passengers_high == b.passengers_high);
    CHECK(a.speed_kmh == b.speed_kmh);
    CHECK(a.neg_log_likelihood == b.neg_log_likelihood);
    CHECK(a.work.fine_rows == b.work.fine_rows);
    CHECK(a.work.coarse_rows == b.work.coarse_rows);
  };
  const auto w1 = est.estimate(whole), c1 = est.estimate(cruise);
  for (int k = 0; k < 3; ++k) est.estimate(k % 2 ? whole : cruise);
  same(est.estimate(whole), w1);
  same(est.estimate(cruise), c1);
  estimate::Estimate w2, c2;
  std::thread([&] { c2 = est.estimate(cruise), w2 = est.estimate(whole); }).join();
  same(w2, w1);
  same(c2, c1);
}
