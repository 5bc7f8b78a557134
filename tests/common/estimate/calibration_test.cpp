#include "common/estimate/calibration.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>
#include <utility>

#include "common/estimate/estimator.hpp"
#include "common/estimate/speed_table.hpp"
#include "support/simulated_ride.hpp"

using namespace paxsense;

namespace {
PsdSummary ride(const CarClass& real, int n, double kmh, std::uint64_t seed) {
  return testing::simulated_ride_summary(real, {1800, 4, seed, kmh, n}, 0.0, seed * 3 + 1);
}

// A car 1.5 t heavier and 4 % softer than its class.
CarClass heavier_and_softer(const CarClass& cls) {
  CarClass real = cls;
  real.carbody_mass_kg += 1500;
  real.carbody_pitch_inertia_kgm2 *= real.carbody_mass_kg / cls.carbody_mass_kg;
  real.bending_stiffness_Nm2 *= 0.96;
  return real;
}

// Mean absolute errors on three long test rides of `real` (30, 110 and 200 passengers at
// 60 km/h), estimated as the class and with calibration `cal`.
std::pair<double, double> mean_errors(const CarClass& cls, const CarClass& real, const estimate::Calibration& cal) {
  const estimate::Estimator raw(cls), fitted(estimate::apply_calibration(cls, cal));
  double err_raw = 0, err_cal = 0;
  for (int n : {30, 110, 200}) {
    const PsdSummary s = ride(real, n, 60, static_cast<std::uint64_t>(100 + n));
    err_raw += std::fabs(raw.estimate(s).passengers - n);
    err_cal += std::fabs(fitted.estimate(s).passengers - n);
  }
  return {err_raw / 3, err_cal / 3};
}
}  // namespace

TEST_CASE("calibration from labelled rides removes the bias of a car that differs from its class", "[calibration]") {
  const CarClass cls = builtin_car_class("metro-zhou2009");
  const CarClass real = heavier_and_softer(cls);
  std::vector<estimate::LabelledRide> labelled;
  int k = 0;
  for (int n : {0, 60, 150}) labelled.push_back({ride(real, n, 45 + 10 * k, 11 + k), static_cast<double>(n), {}}), ++k;
  const auto cal = estimate::calibrate(cls, labelled);
  CHECK(cal.rides == 3);
  CHECK(cal.car_class == cls.name);
  const auto [err_raw, err_cal] = mean_errors(cls, real, cal);
  INFO("offset " << cal.carbody_mass_offset_kg << " kg, EI scale " << cal.bending_stiffness_scale << "; mean error raw " << err_raw
                 << ", calibrated " << err_cal);
  CHECK(err_raw > 15);
  CHECK(err_cal < 6);
  // JSON round trip.
  const auto back = estimate::calibration_from_json(estimate::calibration_to_json(cal));
  CHECK(back.bending_stiffness_scale == Approx(cal.bending_stiffness_scale));
  // The fit's uncertainty: three rides leave a few hundred kg along the mass–stiffness ridge,
  // the two strongly correlated (f² ∝ EI/(m + n·m_p): more mass needs more stiffness).
  INFO("sd " << cal.mass_offset_sd_kg << " kg, ln EI sd " << cal.log_stiffness_sd << ", correlation " << cal.mass_stiffness_correlation);
  CHECK(cal.mass_offset_sd_kg > 20);
  CHECK(cal.mass_offset_sd_kg < 2000);
  CHECK(cal.log_stiffness_sd > 1e-4);
  CHECK(cal.log_stiffness_sd < 0.05);
  CHECK(cal.mass_stiffness_correlation > 0.3);
  CHECK(back.mass_offset_sd_kg == Approx(cal.mass_offset_sd_kg).margin(0.05));
  CHECK(back.log_stiffness_sd == Approx(cal.log_stiffness_sd));
  CHECK(back.mass_stiffness_correlation == Approx(cal.mass_stiffness_correlation));
  // It widens the calibrated car's intervals.
  const estimate::Estimator fitted(estimate::apply_calibration(cls, cal));
  const estimate::Estimator with_sd(estimate::apply_calibration(cls, cal), estimate::calibrated_options(cal));
  const PsdSummary s = ride(real, 110, 60, 210);
  const auto a = fitted.estimate(s), b = with_sd.estimate(s);
  CHECK(a.calibration_sd == 0);
  CHECK(b.calibration_sd > 0.5);
  CHECK(b.passengers == Approx(a.passengers).margin(1e-9));
  CHECK(b.passengers_high - b.passengers_low > a.passengers_high - a.passengers_low);
}

TEST_CASE("calibration from short rides (spectra of the whole ride) removes the bias as well", "[calibration]") {
  // The car of the first test, labelled on four rides of 480 m at 60-75 km/h: too short for a
  // cruise spectrum, so each summary's PSD is of the whole ride, which the estimator models over
  // the traction and braking ramps. The calibration's likelihood models them so too; when it took
  // them as cruises at the ride's speed, this calibration ran into the physical bounds and threw.
  // Measured: 1 120 kg and EI x0.944 (truth 1 500 kg, x0.96), mean error 6.4 against 40.8 as the
  // class. Whole rides hold about a quarter of the Welch segments of the first test's 1 800 m
  // rides, so the bound here is looser than its 6.
  const CarClass cls = builtin_car_class("metro-zhou2009");
  const CarClass real = heavier_and_softer(cls);
  auto short_ride = [&](int n, double kmh, std::uint64_t seed) {
    return testing::simulated_ride_summary(real, {480, 4, seed, kmh, n}, 0.0, seed * 3 + 1);
  };
  std::vector<estimate::LabelledRide> labelled;
  int k = 0;
  for (int n : {0, 60, 150, 220}) {
    labelled.push_back({short_ride(n, 60 + 5 * k, 31 + k), static_cast<double>(n), {}});
    REQUIRE_FALSE(labelled.back().summary.cruise_only);
    ++k;
  }
  const auto cal = estimate::calibrate(cls, labelled);
  const auto [err_raw, err_cal] = mean_errors(cls, real, cal);
  INFO("offset " << cal.carbody_mass_offset_kg << " kg, EI scale " << cal.bending_stiffness_scale << "; mean error raw " << err_raw
                 << ", calibrated " << err_cal);
  CHECK(err_raw > 15);
  CHECK(err_cal < 10);
  CHECK(err_cal < err_raw / 4);
  // The fit's sds carry the estimator's whole-ride factor, as an estimate's interval does: the
  // likelihood counts a whole ride's unlike segments as alike (docs/accuracy.md). Without it the
  // same fit, with sds smaller by its square root.
  estimate::EstimatorOptions alike;
  alike.interval_whole_ride_factor = 1.0;
  const auto narrow = estimate::calibrate(cls, labelled, alike);
  const double factor = estimate::EstimatorOptions{}.interval_whole_ride_factor;
  CHECK(narrow.carbody_mass_offset_kg == Approx(cal.carbody_mass_offset_kg));
  CHECK(narrow.bending_stiffness_scale == Approx(cal.bending_stiffness_scale));
  CHECK(cal.mass_offset_sd_kg == Approx(narrow.mass_offset_sd_kg * std::sqrt(factor)).epsilon(1e-3));
  CHECK(cal.log_stiffness_sd == Approx(narrow.log_stiffness_sd * std::sqrt(factor)).epsilon(1e-3));
  CHECK(cal.mass_stiffness_correlation == Approx(narrow.mass_stiffness_correlation));
}

TEST_CASE("a calibration's uncertainty maps to passengers through the bending mode", "[calibration]") {
  // δn = −δm/m_p + δ(ln EI)·(M + n·m_p)/m_p: 70 kg of mass sd alone is one passenger (m_p 70 kg).
  const CarClass cls = builtin_car_class("metro-zhou2009");
  const PsdSummary s = ride(cls, 100, 60, 31);
  estimate::Calibration c;
  c.car_class = cls.name;
  c.mass_offset_sd_kg = cls.passenger_mass_kg;
  const auto e = estimate::Estimator(cls, estimate::calibrated_options(c)).estimate(s);
  CHECK(e.calibration_sd == Approx(1.0).epsilon(1e-9));
  // Mass and stiffness errors that the ridge compensates (correlation 1, in the ratio the mode
  // sees at this load) cancel.
  c.log_stiffness_sd = c.mass_offset_sd_kg / (cls.carbody_mass_kg + e.passengers * cls.passenger_mass_kg);
  c.mass_stiffness_correlation = 1.0;
  const auto f = estimate::Estimator(cls, estimate::calibrated_options(c)).estimate(s);
  CHECK(f.calibration_sd == Approx(0.0).margin(0.05));
  // Files with other fields out of range are refused.
  auto j = estimate::calibration_to_json(c);
  j["carbody_mass_offset_sd_kg"] = -1;
  CHECK_THROWS_AS(estimate::calibration_from_json(j), estimate::CalibrationError);
  j["carbody_mass_offset_sd_kg"] = 10;
  j["mass_stiffness_correlation"] = 1.5;
  CHECK_THROWS_AS(estimate::calibration_from_json(j), estimate::CalibrationError);
}

TEST_CASE("a labelled ride whose speed the class model gets wrong does not pull the calibration along the mass-stiffness ridge",
          "[calibration]") {
  // Rides of estimator_accuracy's car 6: under the class model the empty ride's best fit is at
  // 66.8 km/h instead of 72.8, and a calibration fitted at that speed went to +2 030 kg, EI x1.095.
  const CarClass cls = builtin_car_class("metro-zhou2009");
  CarClass real = cls;
  real.carbody_mass_kg -= 985;
  real.carbody_pitch_inertia_kgm2 *= real.carbody_mass_kg / cls.carbody_mass_kg;
  real.bending_stiffness_Nm2 *= 1.017;
  const struct {
    sim::Segment seg;
    std::uint64_t seed;
  } rides[] = {{{1800, 6, 10336628576506545235ull, 72.805894308336519, 0}, 14065064966108577208ull},
               {{1800, 4, 10710440834508936200ull, 67.063944015030856, 45}, 7379218999316265219ull},
               {{1800, 4, 5869597547193060291ull, 69.591601822245934, 90}, 6573366539084864860ull},
               {{1800, 4, 7080711286938168502ull, 54.028055575965197, 135}, 7794242369362305271ull},
               {{1800, 6, 11264577105761743591ull, 51.61983826595214, 180}, 2775815626250928744ull},
               {{1800, 5, 7402651386701884325ull, 67.926332641627994, 225}, 13574375694394219539ull}};
  std::vector<estimate::LabelledRide> labelled;
  for (const auto& r : rides) labelled.push_back({testing::simulated_ride_summary(real, r.seg, 0.0, r.seed), static_cast<double>(r.seg.passengers), {}});
  const estimate::Estimator raw(cls);
  const double class_kmh = raw.estimate(labelled[0].summary).speed_kmh;  // builds the class's speed table
  INFO("class model's speed for the empty ride: " << class_kmh << " km/h");
  const std::size_t cached = estimate::speed_table_cache_bytes();
  const auto cal = estimate::calibrate(cls, labelled);
  INFO("offset " << cal.carbody_mass_offset_kg << " kg, EI scale " << cal.bending_stiffness_scale);
  CHECK(std::fabs(cal.carbody_mass_offset_kg - (-985)) < 300);
  CHECK(std::fabs(cal.bending_stiffness_scale - 1.017) < 0.01);
  // The searches under the fitted car's intermediate parameters leave no table in the shared cache.
  CHECK(estimate::speed_table_cache_bytes() == cached);
}

TEST_CASE("calibration refuses too little, inconsistent or foreign input", "[calibration]") {
  const CarClass cls = builtin_car_class("metro-zhou2009");
  const PsdSummary s = ride(cls, 50, 50, 3);
  CHECK_THROWS_AS(estimate::calibrate(cls, {{s, 50, {}}}), estimate::CalibrationError);
  CHECK_THROWS_AS(estimate::calibrate(cls, {{s, 50, {}}, {s, 50, {}}}), estimate::CalibrationError);
  estimate::Calibration c;
  c.car_class = "metro-zhou2009-air";
  CHECK_THROWS_WITH(estimate::apply_calibration(cls, c), Catch::Contains("not 'metro-zhou2009'"));
  c.car_class = cls.name;
  c.bending_stiffness_scale = 3.0;
  CHECK_THROWS_WITH(estimate::apply_calibration(cls, c), Catch::Contains("non-physical"));
  CHECK_THROWS_AS(estimate::calibration_from_json(nlohmann::json{{"car_class", "x"}}), estimate::CalibrationError);
}

TEST_CASE("a segment's track level is learned from its labelled rides and sharpens later estimates on it", "[calibration]") {
  const CarClass cls = builtin_car_class("metro-zhou2009");
  // Segment "S" is one piece of FRA class 5 track (same realisation seed); "T" class 3.
  auto on = [&](std::uint64_t track_seed, int track_class, int n, double kmh, std::uint64_t seed) {
    return testing::simulated_ride_summary(cls, {1800, track_class, track_seed, kmh, n}, 0.0, seed);
  };
  std::vector<estimate::LabelledRide> labelled;
  labelled.push_back({on(42, 5, 0, 45, 1), 0, "S"});
  labelled.push_back({on(42, 5, 80, 60, 2), 80, "S"});
  labelled.push_back({on(42, 5, 160, 70, 3), 160, "S"});
  labelled.push_back({on(7, 3, 40, 55, 4), 40, "T"});
  labelled.push_back({on(9, 4, 120, 50, 5), 120, ""});
  const auto cal = estimate::calibrate(cls, labelled);
  REQUIRE(cal.segments.size() == 2);
  const auto& s = cal.segments.at("S");
  const auto& t = cal.segments.at("T");
  CHECK(s.rides == 3);
  CHECK(s.log_level_sd >= estimate::kMinLevelSd);
  CHECK(t.rides == 1);
  CHECK(t.log_level_sd == estimate::kSingleRideLevelSd);
  // Class 3 track is rougher than class 5: a higher level.
  CHECK(t.log_level_mean > s.log_level_mean + 1.0);
  // JSON round trip keeps the segments.
  const auto back = estimate::calibration_from_json(estimate::calibration_to_json(cal));
  REQUIRE(back.segments.count("S") == 1);
  CHECK(back.segments.at("S").log_level_mean == Approx(s.log_level_mean));
  CHECK(back.segments.at("S").log_level_sd == Approx(s.log_level_sd));
  // A new ride on S: its freely fitted level agrees with what S learned; with S's prior the
  // estimate stays right and the interval is no wider.
  const estimate::Estimator est(estimate::apply_calibration(cls, cal));
  for (const auto& [n, kmh, seed] : {std::tuple{110, 55.0, 50}, std::tuple{30, 40.0, 51}}) {
    const PsdSummary ride = on(42, 5, n, kmh, static_cast<std::uint64_t>(seed));
    const auto free = est.estimate(ride);
    const auto with = est.estimate(ride, std::nullopt, s);
    INFO("truth " << n << ": free " << free.passengers << " [" << free.passengers_low << ", " << free.passengers_high << "] ln a "
                  << std::log(free.track_level) << "; with segment " << with.passengers << " [" << with.passengers_low << ", "
                  << with.passengers_high << "] ln a " << std::log(with.track_level) << "; segment ln a " << s.log_level_mean << " sd "
                  << s.log_level_sd);
    CHECK(std::fabs(std::log(free.track_level) - s.log_level_mean) < 3 * s.log_level_sd);
    CHECK(std::fabs(with.passengers - n) <= 8);
    CHECK(with.passengers_high - with.passengers_low <= free.passengers_high - free.passengers_low + 0.5);
    CHECK(std::fabs(std::log(with.track_level) - s.log_level_mean) <= std::fabs(std::log(free.track_level) - s.log_level_mean) + 1e-6);
  }
  // A tight prior far from the ride's level pulls the level towards it (the prior is used; a
  // long ride's own spectrum pins ln a to a few hundredths, so it does not get all the way).
  const PsdSummary ride = on(42, 5, 110, 55, 50);
  const auto pulled = est.estimate(ride, std::nullopt, estimate::TrackPrior{s.log_level_mean + 2, 0.05, 1});
  CHECK(std::log(pulled.track_level) > std::log(est.estimate(ride).track_level) + 0.2);
  // A segment with a non-positive sd in a calibration file is refused.
  auto j = estimate::calibration_to_json(cal);
  j["segments"]["S"]["log_track_level_sd"] = 0;
  CHECK_THROWS_AS(estimate::calibration_from_json(j), estimate::CalibrationError);
}

TEST_CASE("calibrated cars are estimated on their class's shared table as on tables of their own", "[calibration]") {
  const CarClass cls = builtin_car_class("metro-zhou2009");
  estimate::Calibration heavy, light, far;
  heavy.car_class = light.car_class = far.car_class = cls.name;
  heavy.carbody_mass_offset_kg = 900, heavy.bending_stiffness_scale = 0.97;  // the class car's loads 46 … 355
  light.carbody_mass_offset_kg = -700, light.bending_stiffness_scale = 1.03;  // −22 … 269
  far.carbody_mass_offset_kg = 6000;                                         // 86 … 386: beyond the table
  const estimate::Estimator on_heavy(cls, heavy, estimate::calibrated_options(heavy)), on_light(cls, light, estimate::calibrated_options(light)),
      on_far(cls, far, estimate::calibrated_options(far));
  CHECK(on_heavy.on_class_table());
  CHECK(on_light.on_class_table());
  CHECK_FALSE(on_far.on_class_table());
  CHECK(on_heavy.class_load_map().scale == Approx(1 / 0.97));
  CHECK(on_heavy.car().name == cls.name + "+cal");

  // One table for both calibrated cars at a sensor position, the class's own.
  const PsdSummary first = testing::simulated_ride_summary(estimate::apply_calibration(cls, heavy), {1800, 4, 5, 60, 100}, 0.0, 6);
  const estimate::Estimator plain(cls);
  plain.estimate(first);
  const std::size_t cached = estimate::speed_table_cache_bytes();
  on_heavy.estimate(first);
  on_light.estimate(first);
  CHECK(estimate::speed_table_cache_bytes() == cached);

  // Each car's estimates on the class's table agree with those on its own table, on rides of
  // that car: centre and bogie mounts, an empty and a full car, a whole-ride spectrum, a prior.
  struct Case {
    int n;
    double kmh, length, x;
    std::uint64_t seed;
  };
  const Case cases[] = {{0, 55, 1800, 0, 21}, {95, 70, 2400, 0, 22}, {210, 45, 1500, 8.8, 23}, {140, 60, 420, 0, 24}, {40, 80, 900, 8.8, 25}};
  for (const auto* cal : {&heavy, &light}) {
    const estimate::Estimator& shared = cal == &heavy ? on_heavy : on_light;
    const CarClass car = estimate::apply_calibration(cls, *cal);
    const estimate::Estimator own(car, estimate::calibrated_options(*cal));
    for (const Case& c : cases) {
      const PsdSummary s = testing::simulated_ride_summary(car, {c.length, 4, c.seed, c.kmh, c.n}, c.x, c.seed * 7);
      const auto a = shared.estimate(s), b = own.estimate(s);
      const estimate::Prior prior{c.n + 15.0, 6.0};
      const auto ap = shared.estimate(s, prior), bp = own.estimate(s, prior);
      INFO("offset " << cal->carbody_mass_offset_kg << " kg, n " << c.n << (s.cruise_only ? " cruise" : " whole ride") << ": shared "
                     << a.passengers << " [" << a.passengers_low << ", " << a.passengers_high << "] " << a.speed_kmh << " km/h ln a "
                     << std::log(a.track_level) << "; own " << b.passengers << " [" << b.passengers_low << ", " << b.passengers_high << "] "
                     << b.speed_kmh << " km/h ln a " << std::log(b.track_level) << "; with prior " << ap.passengers << " / "
                     << bp.passengers);
      // (Measured: 0.2 passengers apart at most, the speeds 0.01 km/h, ln a 0.02.)
      CHECK(std::fabs(a.passengers - b.passengers) < 0.5);
      CHECK(std::fabs(a.passengers_low - b.passengers_low) < 0.5);
      CHECK(std::fabs(a.passengers_high - b.passengers_high) < 0.5);
      CHECK(std::fabs(a.speed_kmh - b.speed_kmh) < 0.1);
      CHECK(std::fabs(std::log(a.track_level / b.track_level)) < 0.03);
      CHECK(std::fabs(ap.passengers - bp.passengers) < 0.5);
      CHECK(a.passengers >= 0);
      CHECK(a.passengers_low >= 0);
      CHECK(a.at_bound == b.at_bound);
    }
  }
  // The car beyond the table's loads has a table of its own and estimates a ride of itself.
  const PsdSummary s = testing::simulated_ride_summary(estimate::apply_calibration(cls, far), {1800, 4, 31, 60, 120}, 0.0, 32);
  CHECK(std::fabs(on_far.estimate(s).passengers - 120) < 10);
  CHECK(estimate::speed_table_cache_bytes() > cached);
}

TEST_CASE("a coarse cell found again by another scan is refined again at that scan's load", "[calibration]") {
  // A calibrated car of estimator_accuracy's seed 99 (1 491 kg lighter and 4.2 % stiffer than its
  // class, calibrated at −1 312 kg and ×1.049) on a 2 970 m ride with 115 s of cruise at 78.2 km/h
  // and 172 passengers. On the class's table the light scan refined the true speed's coarse cell
  // to its comb minimum at 83.5 km/h; the middle scan found the cell again, and it was not refined
  // again, so the search ended at the 300-passenger bound and 34.9 km/h, −ℓ 961 above the optimum.
  const CarClass cls = builtin_car_class("metro-zhou2009");
  CarClass real = cls;
  real.carbody_mass_kg += -1490.6695991906888;
  real.carbody_pitch_inertia_kgm2 *= real.carbody_mass_kg / cls.carbody_mass_kg;
  real.bending_stiffness_Nm2 *= 1.0424655195427401;
  estimate::Calibration cal;
  cal.car_class = cls.name;
  cal.carbody_mass_offset_kg = -1312.5;
  cal.bending_stiffness_scale = 1.0489739542678975;
  cal.mass_offset_sd_kg = 283.49680094265454;
  cal.log_stiffness_sd = 0.0084447131343069453;
  cal.mass_stiffness_correlation = 0.98834128917888131;
  const PsdSummary s = testing::simulated_ride_summary(real, {2970, 6, 1744758268667298828ULL, 78.218881654714139, 172}, cls.bogie_half_distance_m,
                                                       12420857238024150225ULL);
  REQUIRE(s.cruise_only);
  const estimate::Estimator est(cls, cal, estimate::calibrated_options(cal));
  REQUIRE(est.on_class_table());
  const auto e = est.estimate(s);
  INFO(e.passengers << " [" << e.passengers_low << ", " << e.passengers_high << "] at " << e.speed_kmh << " km/h");
  CHECK(std::fabs(e.speed_kmh - 78.2) < 0.5);
  CHECK(e.passengers_low <= 172);
  CHECK(e.passengers_high >= 172);
}
