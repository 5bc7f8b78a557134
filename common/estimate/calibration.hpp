#pragma once
// A car's calibration: how the real car differs from its class, fitted from labelled rides.
//
// Fitted by maximum likelihood (the estimator's own Whittle likelihood, summed over the rides,
// each ride's speed and track level profiled out) over two parameters that real cars do not
// share with their class and that move the bending mode: the carbody mass offset (kg; includes
// fittings, seats, a sensor mounting's effective mass) and the bending-stiffness scale (EI).
// Rides at two or more loads separate them (f² ∝ EI / (m + n·m_p)). At least two rides with
// different counts are required, one of them ideally empty. Each ride's speed comes from the
// estimator's search with its load held near the label, searched again under the fitted car
// (a ride fitted at a wrong speed would pull the fit along that ridge; by the exact search, so
// that no speed table is built or cached for intermediate parameters), then refined locally.
//
// Segments: labelled rides may name the track segment they ran on. For each segment the fitted
// track level a of its rides (at the labelled load, the calibrated car, speed refined) becomes a
// TrackPrior on ln a: the mean of their ln a, sd their sample sd but at least kMinLevelSd (one
// ride: kSingleRideLevelSd). Later rides on that segment are estimated with it.
//
// JSON (the file `paxsense calibrate` writes, the estimator and server read):
//   {"car_class": "metro-zhou2009", "carbody_mass_offset_kg": -350.0, "bending_stiffness_scale":
//    1.021, "noise_ug_per_rthz": 150, "rides": 6, "neg_log_likelihood": …,
//    "carbody_mass_offset_sd_kg": 240.0, "bending_stiffness_log_sd": 0.004, "mass_stiffness_correlation": 0.9,
//    "segments": {"A-B": {"log_track_level": -0.21, "log_track_level_sd": 0.1, "rides": 3}}}
// Validation: a fitted value outside the physical range (|offset| > 30 % of the class mass,
// EI scale outside 0.6–1.6) is refused with CalibrationError, never silently used.

#include <stdexcept>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "common/estimate/estimator.hpp"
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
  // The fit's uncertainty (inverse Hessian of the summed −ℓ times the rides' mean variance
  // inflation F). Absent from a file: zero, i.e. the calibration taken as exact.
  double mass_offset_sd_kg = 0;
  double log_stiffness_sd = 0;
  double mass_stiffness_correlation = 0;
  std::map<std::string, TrackPrior> segments;  // by segment id
};

// The estimator options that carry a calibration's uncertainty into the intervals (and its noise).
EstimatorOptions calibrated_options(const Calibration& c, EstimatorOptions base = {});

inline constexpr double kMinLevelSd = 0.1;
inline constexpr double kSingleRideLevelSd = 0.25;

struct LabelledRide {
  PsdSummary summary;  // one ride (its final summary)
  double passengers = 0;
  std::string segment;  // optional: the track segment it ran on
};

// Checks ranges against the class; throws CalibrationError.
void validate(const Calibration& c, const CarClass& car);
// The class with the calibration applied (name gets "+cal").
CarClass apply_calibration(const CarClass& car, const Calibration& c);
// Fits a calibration. Throws CalibrationError for too few or unusable rides or a non-physical fit.
// options: the estimator's (the sensor's noise density, its band, the ramps a whole ride's
// spectrum is modelled over, the whole-ride factor of the fit's variance, the searches' speed
// range).
Calibration calibrate(const CarClass& car, const std::vector<LabelledRide>& rides, const EstimatorOptions& options = {});

nlohmann::json calibration_to_json(const Calibration& c);
Calibration calibration_from_json(const nlohmann::json& j);
Calibration load_calibration_file(const std::string& path);

}  // namespace paxsense::estimate
