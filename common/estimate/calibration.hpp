#pragma once
// A car's calibration: how the real car differs from its class, fitted from labelled rides.
//
// Fitted by maximum likelihood (the estimator's own Whittle likelihood, summed over the rides,
// each ride's speed and track level profiled out) over two parameters that real cars do not
// share with their class and that move the bending mode: the carbody mass offset (kg; includes
// fittings, seats, a sensor mounting's effective mass) and the bending-stiffness scale (EI).
// Rides at two or more loads separate them (f² ∝ EI / (m + n·m_p)). At least two rides with
// different counts are required, one of them ideally empty.
//
// JSON (the file `paxsense calibrate` writes, the estimator and server read):
//   {"car_class": "metro-zhou2009", "carbody_mass_offset_kg": -350.0, "bending_stiffness_scale":
//    1.021, "noise_ug_per_rthz": 150, "rides": 6, "neg_log_likelihood": …}
// Validation: a fitted value outside the physical range (|offset| > 30 % of the class mass,
// EI scale outside 0.6–1.6) is refused with CalibrationError, never silently used.

#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "common/summary/summary.hpp"
#include "common/vehicle/car_class.hpp"

namespace paxsense::estimate {

class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Calibration {
  std::string car_class;
  double carbody_mass_offset_kg = 0;
  double bending_stiffness_scale = 1;
  double noise_ug_per_rthz = 150;
  int rides = 0;
  double neg_log_likelihood = 0;
};

struct LabelledRide {
  PsdSummary summary;  // one ride (its final summary)
  double passengers = 0;
};

// Checks ranges against the class; throws CalibrationError.
void validate(const Calibration& c, const CarClass& car);
// The class with the calibration applied (name gets "+cal").
CarClass apply_calibration(const CarClass& car, const Calibration& c);
// Fits a calibration. Throws CalibrationError for too few or unusable rides or a non-physical fit.
Calibration calibrate(const CarClass& car, const std::vector<LabelledRide>& rides, double noise_ug_per_rthz = 150);

nlohmann::json calibration_to_json(const Calibration& c);
Calibration calibration_from_json(const nlohmann::json& j);
Calibration load_calibration_file(const std::string& path);

}  // namespace paxsense::estimate
