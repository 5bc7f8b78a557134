#include "common/estimate/calibration.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>

#include "common/estimate/estimator.hpp"
#include "support/simulated_ride.hpp"

using namespace paxsense;

namespace {
PsdSummary ride(const CarClass& real, int n, double kmh, std::uint64_t seed) {
  return testing::simulated_ride_summary(real, {1800, 4, seed, kmh, n}, 0.0, seed * 3 + 1);
}
}  // namespace

TEST_CASE("calibration from labelled rides removes the bias of a car that differs from its class", "[calibration]") {
  const CarClass cls = builtin_car_class("metro-zhou2009");
  CarClass real = cls;  // this car is 1.5 t heavier and 4 % softer than its class
  real.carbody_mass_kg += 1500;
  real.carbody_pitch_inertia_kgm2 *= real.carbody_mass_kg / cls.carbody_mass_kg;
  real.bending_stiffness_Nm2 *= 0.96;
  std::vector<estimate::LabelledRide> labelled;
  int k = 0;
  for (int n : {0, 60, 150}) labelled.push_back({ride(real, n, 45 + 10 * k, 11 + k), static_cast<double>(n)}), ++k;
  const auto cal = estimate::calibrate(cls, labelled);
  CHECK(cal.rides == 3);
  CHECK(cal.car_class == cls.name);
  const estimate::Estimator raw(cls), fitted(estimate::apply_calibration(cls, cal));
  double err_raw = 0, err_cal = 0;
  for (int n : {30, 110, 200}) {
    const PsdSummary s = ride(real, n, 60, static_cast<std::uint64_t>(100 + n));
    err_raw += std::fabs(raw.estimate(s).passengers - n);
    err_cal += std::fabs(fitted.estimate(s).passengers - n);
  }
  INFO("offset " << cal.carbody_mass_offset_kg << " kg, EI scale " << cal.bending_stiffness_scale << "; mean error raw "
                 << err_raw / 3 << ", calibrated " << err_cal / 3);
  CHECK(err_raw / 3 > 15);
  CHECK(err_cal / 3 < 6);
  // JSON round trip.
  const auto back = estimate::calibration_from_json(estimate::calibration_to_json(cal));
  CHECK(back.bending_stiffness_scale == Approx(cal.bending_stiffness_scale));
}

TEST_CASE("calibration refuses too little, inconsistent or foreign input", "[calibration]") {
  const CarClass cls = builtin_car_class("metro-zhou2009");
  const PsdSummary s = ride(cls, 50, 50, 3);
  CHECK_THROWS_AS(estimate::calibrate(cls, {{s, 50}}), estimate::CalibrationError);
  CHECK_THROWS_AS(estimate::calibrate(cls, {{s, 50}, {s, 50}}), estimate::CalibrationError);
  estimate::Calibration c;
  c.car_class = "metro-zhou2009-air";
  CHECK_THROWS_WITH(estimate::apply_calibration(cls, c), Catch::Contains("not 'metro-zhou2009'"));
  c.car_class = cls.name;
  c.bending_stiffness_scale = 3.0;
  CHECK_THROWS_WITH(estimate::apply_calibration(cls, c), Catch::Contains("non-physical"));
  CHECK_THROWS_AS(estimate::calibration_from_json(nlohmann::json{{"car_class", "x"}}), estimate::CalibrationError);
}
