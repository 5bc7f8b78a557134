#include "common/estimate/estimator.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>

#include "support/searches.hpp"
#include "support/simulated_ride.hpp"

using namespace paxsense;
using estimate::OccupancyStatus;
using testing::ride_summary;
using testing::Searches;

TEST_CASE("occupancy thresholds on seated and standing capacity", "[estimate]") {
  // 50 seated, 150 standing.
  CHECK(estimate::occupancy_status(1, 50, 150) == OccupancyStatus::kEmpty);
  CHECK(estimate::occupancy_status(10, 50, 150) == OccupancyStatus::kManySeatsAvailable);
  CHECK(estimate::occupancy_status(30, 50, 150) == OccupancyStatus::kFewSeatsAvailable);
  CHECK(estimate::occupancy_status(80, 50, 150) == OccupancyStatus::kStandingRoomOnly);
  CHECK(estimate::occupancy_status(160, 50, 150) == OccupancyStatus::kCrushedStandingRoomOnly);
  CHECK(estimate::occupancy_status(200, 50, 150) == OccupancyStatus::kFull);
  CHECK(estimate::load_percent(100, 50, 150) == Approx(50));
  CHECK(std::string(estimate::to_string(OccupancyStatus::kFull)) == "FULL");
}

TEST_CASE("estimator recovers the load of simulated rides, speed unknown", "[estimate]") {
  const CarClass car = builtin_car_class("metro-zhou2009");
  const estimate::Estimator est(car);
  struct Case {
    int n;
    double kmh;
    int track;
    double x;
  };
  for (const Case c : {Case{0, 50, 4, 0.0}, Case{45, 70, 5, 0.0}, Case{120, 40, 3, 0.0}, Case{220, 60, 4, 0.0}, Case{90, 55, 4, 8.75}}) {
    const PsdSummary s = ride_summary(car, c.n, c.kmh, c.track, c.x, static_cast<std::uint64_t>(c.n + 7));
    const auto e = est.estimate(s);
    INFO("truth " << c.n << " at " << c.kmh << " km/h class " << c.track << " x " << c.x << ": " << e.passengers << " ["
                  << e.passengers_low << ", " << e.passengers_high << "] at " << e.speed_kmh << " km/h, K=" << e.n_avg);
    CHECK(std::fabs(e.passengers - c.n) <= 8);
    CHECK(e.passengers_low <= e.passengers);
    CHECK(e.passengers_high >= e.passengers);
    CHECK(e.passengers_low - 4 <= c.n);
    CHECK(e.passengers_high + 4 >= c.n);
    CHECK(e.speed_kmh == Approx(c.kmh).margin(1.0));
    CHECK(s.cruise_only);
  }
}

TEST_CASE("air-spring car: estimated from the bending mode", "[estimate]") {
  const CarClass car = builtin_car_class("metro-zhou2009-air");
  const estimate::Estimator est(car);
  const auto e = est.estimate(ride_summary(car, 150, 60, 4, 0.0, 5));
  CHECK(std::fabs(e.passengers - 150) <= 10);
}

TEST_CASE("estimator refuses what it cannot use", "[estimate]") {
  CHECK_THROWS_AS(estimate::Estimator(builtin_car_class("two-dof-report")), estimate::EstimateError);
  const estimate::Estimator est(builtin_car_class("metro-zhou2009"));
  PsdSummary s;
  s.fs_hz = 100;
  s.nperseg = 1024;
  s.first_bin = 4;
  s.psd.assign(304, 1e-4);
  s.n_avg = 0;
  CHECK_THROWS_AS(est.estimate(s), estimate::EstimateError);
  s.n_avg = 10;
  s.psd.assign(50, 1e-4);  // band ends at 5 Hz
  CHECK_THROWS_AS(est.estimate(s), estimate::EstimateError);
  CHECK_THROWS_AS(est.estimate(std::vector<PsdSummary>{}), estimate::EstimateError);
}

TEST_CASE("whole rides: the likelihood and model PSD it exposes are the search's own model", "[estimate]") {
  // A 420 m ride: its spectrum is of the whole ride, modelled over the traction and braking ramps.
  // neg_log_likelihood (the fit endpoint refits the level with it, the accuracy bench its bound)
  // gave the cruise model's −ℓ and level for such a spectrum, while model_psd and the search use
  // the ramps: at the exact search's optimum (205.9 passengers, 60.1 km/h) it gave −3 977 against
  // the search's −5 788, and a level 13 times the search's.
  const CarClass car = builtin_car_class("metro-zhou2009");
  const Searches searches(car);
  const PsdSummary s = testing::simulated_ride_summary(car, {420, 3, 200, 60, 200}, 0.0, 250);
  REQUIRE_FALSE(s.cruise_only);
  const auto x = searches.exact.estimate(s);
  double level = 0;
  const double nll = searches.exact.neg_log_likelihood(s, x.passengers, x.speed_kmh / 3.6, &level);
  INFO("exact search " << x.passengers << " at " << x.speed_kmh << " km/h, -l " << x.neg_log_likelihood << ", level " << x.track_level
                       << "; neg_log_likelihood there " << nll << ", level " << level);
  CHECK(nll == Approx(x.neg_log_likelihood).margin(0.5));
  CHECK(level == Approx(x.track_level).epsilon(0.02));
  // The Whittle −ℓ of model_psd at that level is the value neg_log_likelihood gives.
  const auto m = searches.exact.model_psd(s, x.passengers, x.speed_kmh / 3.6, level);
  const double df = s.fs_hz / static_cast<double>(s.nperseg);
  const auto k_lo = static_cast<std::size_t>(std::ceil(searches.exact.options().band_low_hz / df - 1e-9));
  double direct = 0;
  for (std::size_t i = 0; i < m.size(); ++i) {
    const double p = s.psd[k_lo + i - s.first_bin];
    direct += std::log(m[i]) + p / m[i];
  }
  CHECK(static_cast<double>(s.n_avg) * direct == Approx(nll).margin(1e-6 * std::fabs(nll) + 1e-6));
}

TEST_CASE("whole rides: the ramps are modelled at the fleet's service acceleration", "[estimate]") {
  // Four short rides (520 m at 64-76 km/h: whole-ride spectra) of a fleet that accelerates and
  // brakes at 0.8 m/s², estimated with the default 1.0 and with ramp_accel_mps2 set to the
  // fleet's 0.8. Measured: with 1.0 the two heavier rides were fitted at 91.5 and 91.9 km/h (they
  // peak at about 71) and the mean error was 6.0 passengers; with 0.8, 3.4, and −ℓ lower by 95
  // summed over the four (by 19-49 on three rides; 1 higher on the fourth).
  const CarClass car = builtin_car_class("metro-zhou2009");
  estimate::EstimatorOptions fleet;
  fleet.ramp_accel_mps2 = 0.8;
  const estimate::Estimator assumed(car), right(car, fleet);
  double err_assumed = 0, err_right = 0, nll_assumed = 0, nll_right = 0;
  const int loads[] = {40, 100, 160, 220};
  for (int i = 0; i < 4; ++i) {
    const int n = loads[i];
    const PsdSummary s = testing::simulated_ride_summary(car, {520, 4, static_cast<std::uint64_t>(300 + i), 64.0 + 4 * i, n}, 0.0,
                                                         static_cast<std::uint64_t>(400 + i), 15, 0.8);
    REQUIRE_FALSE(s.cruise_only);
    const auto a = assumed.estimate(s), b = right.estimate(s);
    INFO("truth " << n << ": at 1.0 m/s2 " << a.passengers << " at " << a.speed_kmh << " km/h, -l " << a.neg_log_likelihood << "; at 0.8 "
                  << b.passengers << " at " << b.speed_kmh << " km/h, -l " << b.neg_log_likelihood);
    err_assumed += std::fabs(a.passengers - n), err_right += std::fabs(b.passengers - n);
    nll_assumed += a.neg_log_likelihood, nll_right += b.neg_log_likelihood;
    CHECK(b.speed_kmh < 75);  // none beyond what the ride reaches
  }
  INFO("mean error at 1.0 m/s2 " << err_assumed / 4 << ", at 0.8 " << err_right / 4 << "; summed -l " << nll_assumed << " and " << nll_right);
  CHECK(nll_right < nll_assumed - 10);  // a likelihood ratio of e^10 for the fleet's ramps
  CHECK(err_right < err_assumed);
}

TEST_CASE("a spectrum the model does not hold is flagged as a poor fit", "[estimate]") {
  const CarClass car = builtin_car_class("metro-zhou2009");
  const Searches searches(car);
  for (const double length : {1800.0, 500.0}) {
    const PsdSummary bogie = testing::simulated_ride_summary(car, {length, 4, 21, 65, 160}, 8.75, 26);
    // The same ride as the exact search sees it: both searches give the deviance of their own fit.
    const auto t = searches.table.estimate(bogie), x = searches.exact.estimate(bogie);
    INFO(length << " m: table " << t.passengers << " deviance " << t.deviance_per_bin << "; exact " << x.passengers << " deviance "
                << x.deviance_per_bin);
    CHECK_FALSE(t.poor_fit);
    CHECK(t.deviance_per_bin == Approx(x.deviance_per_bin).margin(0.1));
    // A sensor above the bogie that the summary says is at the centre: the bogie's motion is
    // in its spectrum, and no load of a centre mount's model explains it.
    PsdSummary told_centre = bogie;
    told_centre.position_m = 0.0;
    const auto c = searches.table.estimate(told_centre);
    INFO("told centre: " << c.passengers << " deviance " << c.deviance_per_bin);
    CHECK(c.poor_fit);
    CHECK(c.deviance_per_bin > 5.0);
    // A sensor four times as noisy as the model's (600 µg/√Hz for 150).
    PsdSummary noisy = testing::simulated_ride_summary(car, {length, 4, 21, 65, 160}, 0.0, 26);
    const double nd = 600e-6 * 9.80665;
    for (double& p : noisy.psd) p += nd * nd;
    const auto n = searches.table.estimate(noisy);
    INFO("noisy: " << n.passengers << " deviance " << n.deviance_per_bin);
    CHECK(n.poor_fit);
  }
}

TEST_CASE("an interim summary is modelled as the ride so far: the traction ramp and the cruise", "[estimate]") {
  // An agent sends the ride so far every interim_s; 40 s into a ride the cruise is too short for
  // a spectrum of its own, so the spectrum is of the whole ride so far, with no braking ramp in it.
  // Modelled as a whole ride (both ramps) the speed could not pass a·T/2 = 72 km/h: on these five
  // rides the loads erred by 20.8 passengers on average (up to 37), deviances 2.95–3.91 per bin,
  // against 4.1 and 1.21–2.05 modelled as the ride so far.
  const CarClass car = builtin_car_class("metro-zhou2009");
  const estimate::Estimator est(car);
  double err_one = 0, err_two = 0;
  int rides = 0;
  for (const int n : {10, 40, 90, 150, 220}) {
    const auto all = testing::simulated_ride_summaries(car, {1800, 4, static_cast<std::uint64_t>(n + 80), 80, n}, 0.0, static_cast<std::uint64_t>(n + 7), 20);
    const auto at40 = std::find_if(all.begin(), all.end(), [](const PsdSummary& s) { return !s.final && s.ride_end_ms - s.ride_start_ms == 40000; });
    REQUIRE(at40 != all.end());
    REQUIRE_FALSE(at40->cruise_only);
    PsdSummary as_whole = *at40;
    as_whole.final = true;  // the same spectrum taken as a whole ride's
    const auto one = est.estimate(*at40), two = est.estimate(as_whole);
    INFO("truth " << n << " at 80 km/h: as the ride so far " << one.passengers << " at " << one.speed_kmh << " km/h, deviance "
                  << one.deviance_per_bin << "; as a whole ride " << two.passengers << " at " << two.speed_kmh << " km/h, deviance "
                  << two.deviance_per_bin);
    CHECK(one.speed_kmh == Approx(80).margin(2));
    CHECK(std::fabs(one.passengers - n) <= 12);
    CHECK(one.deviance_per_bin < 2.5);
    CHECK_FALSE(one.poor_fit);
    CHECK(two.speed_kmh < 75);
    CHECK(one.deviance_per_bin < two.deviance_per_bin);
    CHECK(one.ramps == 1);  // (fitted as a braking ride too, EstimatorOptions::interim_braking_model, and not kept)
    CHECK(one.work.braking_searches == 1);
    err_one += std::fabs(one.passengers - n), err_two += std::fabs(two.passengers - n), ++rides;
  }
  INFO("mean errors: as the ride so far " << err_one / rides << ", as a whole ride " << err_two / rides);
  CHECK(err_one < 0.5 * err_two);
}

TEST_CASE("an interim summary of a short ride already braking is fitted as a braking ride", "[estimate]") {
  // 960 m at 80 km/h with ramps at 1 m/s²: 22 s of traction, 21 s of cruise, braking from 43 s.
  // The interim summary 60 s in is of the whole ride so far (its cruise too short for a spectrum
  // of its own) and holds most of the braking ramp, which the model of the ride so far does not.
  // On these five rides: mean error 3.3 passengers with both models, 5.5 as the ride so far only;
  // on the 21 such spectra of estimator_accuracy 960 0 at 60 s, 4.5 against 7.2 (docs/accuracy.md).
  const CarClass car = builtin_car_class("metro-zhou2009");
  const estimate::Estimator both(car);
  estimate::EstimatorOptions one_model;
  one_model.interim_braking_model = false;
  const estimate::Estimator so_far(car, one_model);
  double err_both = 0, err_so_far = 0;
  int rides = 0, braking_kept = 0, covered = 0;
  for (const int n : {15, 60, 110, 160, 210}) {
    const auto all = testing::simulated_ride_summaries(car, {960, 4, static_cast<std::uint64_t>(n + 300), 80, n}, 0.0, static_cast<std::uint64_t>(n + 301), 20);
    const auto at60 = std::find_if(all.begin(), all.end(), [](const PsdSummary& s) { return !s.final && s.ride_end_ms - s.ride_start_ms == 60000; });
    REQUIRE(at60 != all.end());
    REQUIRE_FALSE(at60->cruise_only);
    const auto b = both.estimate(*at60), o = so_far.estimate(*at60);
    INFO("truth " << n << ": both models " << b.passengers << " [" << b.passengers_low << ", " << b.passengers_high << "] ramps " << b.ramps
                  << " deviance " << b.deviance_per_bin << "; the ride so far only " << o.passengers << " [" << o.passengers_low << ", "
                  << o.passengers_high << "] deviance " << o.deviance_per_bin);
    CHECK(b.work.braking_searches == 1);
    CHECK(o.work.braking_searches == 0);
    CHECK(o.ramps == 1);
    CHECK(b.neg_log_likelihood <= o.neg_log_likelihood + 1e-6);  // the likelier of the two fits
    braking_kept += b.ramps == 2;
    covered += b.passengers_low <= n && n <= b.passengers_high;
    err_both += std::fabs(b.passengers - n), err_so_far += std::fabs(o.passengers - n), ++rides;
  }
  INFO("mean errors: both models " << err_both / rides << ", the ride so far only " << err_so_far / rides << "; braking kept " << braking_kept
                                   << ", intervals covering " << covered);
  CHECK(braking_kept >= 4);
  CHECK(covered >= 4);
  CHECK(err_both < 0.8 * err_so_far);
}

TEST_CASE("a spectrum of two Welch averages gets the wider interval of few segments", "[estimate]") {
  // Every ride's first interim summary, 20 s in, holds two Welch segments; its interval takes
  // EstimatorOptions::interval_few_segments_factor. The 40 s one (six segments) does not.
  const CarClass car = builtin_car_class("metro-zhou2009");
  estimate::EstimatorOptions plain;
  plain.interval_few_segments_factor = 1.0;
  const estimate::Estimator shipped(car), without(car, plain);
  REQUIRE(shipped.options().interval_few_segments_factor > 1.0);
  const auto all = testing::simulated_ride_summaries(car, {1800, 4, 170, 70, 120}, 0.0, 171, 20);
  auto at = [&](std::int64_t ms) { return std::find_if(all.begin(), all.end(), [&](const PsdSummary& s) { return !s.final && s.ride_end_ms - s.ride_start_ms == ms; }); };
  const auto at20 = at(20000), at40 = at(40000);
  REQUIRE(at20 != all.end());
  REQUIRE(at40 != all.end());
  REQUIRE(at20->n_avg <= shipped.options().few_segments);
  REQUIRE(at40->n_avg > shipped.options().few_segments);
  const auto wide = shipped.estimate(*at20), narrow = without.estimate(*at20);
  INFO("20 s: " << wide.passengers << " [" << wide.passengers_low << ", " << wide.passengers_high << "] against [" << narrow.passengers_low << ", "
                << narrow.passengers_high << "]");
  CHECK(wide.passengers == Approx(narrow.passengers));
  // (An end may lie at another mode's load, widen_to_modes, the same for both.)
  CHECK(wide.passengers_low <= narrow.passengers_low);
  CHECK(wide.passengers_high >= narrow.passengers_high);
  CHECK(wide.passengers_high - wide.passengers_low > narrow.passengers_high - narrow.passengers_low + 1.0);
  const auto a = shipped.estimate(*at40), b = without.estimate(*at40);
  CHECK(a.passengers_low == Approx(b.passengers_low));
  CHECK(a.passengers_high == Approx(b.passengers_high));
}
