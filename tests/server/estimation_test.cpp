#include "server/estimation.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "common/estimate/calibration.hpp"

using namespace paxsense;
using namespace paxsense::server;

TEST_CASE("the estimation service's estimators carry its options, a calibrated car's too", "[estimation]") {
  // paxsense-server --service-accel sets the ramps of whole-ride spectra for the fleet.
  Store store(":memory:");
  Metrics metrics;
  estimate::EstimatorOptions options;
  options.ramp_accel_mps2 = 0.8;
  EstimationService service(store, metrics, options);
  CHECK(service.options().ramp_accel_mps2 == 0.8);
  CarRow plain;
  plain.car_id = "car-1";
  plain.car_class = "metro-zhou2009";
  CHECK(service.estimator_for(plain)->options().ramp_accel_mps2 == 0.8);
  estimate::Calibration cal;
  cal.car_class = "metro-zhou2009";
  cal.carbody_mass_offset_kg = 400;
  cal.bending_stiffness_scale = 1.01;
  cal.noise_ug_per_rthz = 180;
  CarRow calibrated = plain;
  calibrated.car_id = "car-2";
  calibrated.calibration = estimate::calibration_to_json(cal).dump();
  const auto e = service.estimator_for(calibrated);
  CHECK(e->options().ramp_accel_mps2 == 0.8);
  CHECK(e->options().noise_ug_per_rthz == 180);  // the calibration's own
  // The default service: the estimator's default.
  EstimationService defaults(store, metrics);
  CHECK(defaults.estimator_for(plain)->options().ramp_accel_mps2 == estimate::EstimatorOptions{}.ramp_accel_mps2);
}
