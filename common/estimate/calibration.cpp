#include "common/estimate/calibration.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <map>
#include <set>

#include "common/estimate/estimator.hpp"

namespace paxsense::estimate {

using nlohmann::json;

void validate(const Calibration& c, const CarClass& car) {
  if (c.car_class != car.name) throw CalibrationError("calibration is for car class '" + c.car_class + "', not '" + car.name + "'");
  if (!std::isfinite(c.carbody_mass_offset_kg) || std::fabs(c.carbody_mass_offset_kg) > 0.3 * car.carbody_mass_kg)
    throw CalibrationError("non-physical carbody mass offset " + std::to_string(c.carbody_mass_offset_kg) + " kg");
  if (!std::isfinite(c.bending_stiffness_scale) || c.bending_stiffness_scale < 0.6 || c.bending_stiffness_scale > 1.6)
    throw CalibrationError("non-physical bending stiffness scale " + std::to_string(c.bending_stiffness_scale));
  if (!(c.noise_ug_per_rthz >= 0 && c.noise_ug_per_rthz < 1e5)) throw CalibrationError("noise density out of range");
}

CarClass apply_calibration(const CarClass& car, const Calibration& c) {
  validate(c, car);
  CarClass out = car;
  out.carbody_mass_kg += c.carbody_mass_offset_kg;
  // The pitch inertia follows the mass (same distribution).
  out.carbody_pitch_inertia_kgm2 *= out.carbody_mass_kg / car.carbody_mass_kg;
  out.bending_stiffness_Nm2 *= c.bending_stiffness_scale;
  out.name = car.name + "+cal";
  return out;
}

namespace {

// Σ over rides of −ℓ at the labelled load, each ride's speed refined locally around v0.
double objective(const CarClass& car, const std::vector<LabelledRide>& rides, const std::vector<double>& v0, double noise,
                 std::vector<double>* v_out) {
  EstimatorOptions o;
  o.noise_ug_per_rthz = noise;
  double total = 0;
  for (std::size_t i = 0; i < rides.size(); ++i) {
    // A two-point bank at the labelled load: only that load is ever evaluated.
    const ModelBank bank(car, bank_key(car, rides[i].summary, o), rides[i].passengers, 1.0, 2);
    struct {
      const ModelBank& b;
      double noise;
      double neg_log_likelihood(const PsdSummary& s, double n, double vv) const {
        return whittle_neg_log_likelihood(b, s, n, vv, noise);
      }
    } est{bank, noise};
    // Golden section on V within ±0.4 %.
    const double r = 0.6180339887498949;
    double a = v0[i] * 0.996, b = v0[i] * 1.004, c = b - r * (b - a), d = a + r * (b - a);
    double fc = est.neg_log_likelihood(rides[i].summary, rides[i].passengers, c);
    double fd = est.neg_log_likelihood(rides[i].summary, rides[i].passengers, d);
    for (int it = 0; it < 12; ++it) {
      if (fc < fd) {
        b = d, d = c, fd = fc, c = b - r * (b - a);
        fc = est.neg_log_likelihood(rides[i].summary, rides[i].passengers, c);
      } else {
        a = c, c = d, fc = fd, d = a + r * (b - a);
        fd = est.neg_log_likelihood(rides[i].summary, rides[i].passengers, d);
      }
    }
    total += std::min(fc, fd);
    if (v_out) (*v_out)[i] = fc < fd ? c : d;
  }
  return total;
}

}  // namespace

Calibration calibrate(const CarClass& car, const std::vector<LabelledRide>& rides, double noise) {
  if (rides.size() < 2) throw CalibrationError("calibration needs at least 2 labelled rides (an empty one and a counted one)");
  std::set<long> loads;
  for (const auto& r : rides) {
    if (!(r.passengers >= 0 && r.passengers <= 400)) throw CalibrationError("labelled passengers must be 0-400");
    loads.insert(std::lround(r.passengers));
  }
  if (loads.size() < 2) throw CalibrationError("labelled rides must have at least two different passenger counts");
  // Speeds from the class model (robust to small parameter errors: the comb pins them).
  EstimatorOptions eo;
  eo.noise_ug_per_rthz = noise;
  const Estimator base(car, eo);
  std::vector<double> v(rides.size());
  for (std::size_t i = 0; i < rides.size(); ++i) {
    try {
      v[i] = base.estimate(rides[i].summary).speed_kmh / 3.6;
    } catch (const EstimateError& e) {
      throw CalibrationError("ride " + std::to_string(i + 1) + ": " + e.what());
    }
  }
  // Coordinate search over (mass offset, ln EI scale), shrinking steps.
  Calibration c;
  c.car_class = car.name;
  c.noise_ug_per_rthz = noise;
  auto eval = [&](double dm, double ls) {
    Calibration t = c;
    t.carbody_mass_offset_kg = dm;
    t.bending_stiffness_scale = std::exp(ls);
    if (std::fabs(dm) > 0.3 * car.carbody_mass_kg || std::exp(ls) < 0.6 || std::exp(ls) > 1.6) return 1e300;
    return objective(apply_calibration(car, t), rides, v, noise, nullptr);
  };
  double dm = 0, ls = 0, best = eval(dm, ls);
  double step_m = 0.04 * car.carbody_mass_kg, step_s = 0.04;
  for (int round = 0; round < 40 && (step_m > 5 || step_s > 2e-4); ++round) {
    bool moved = false;
    for (const auto& [ddm, dls] : {std::pair{step_m, 0.0}, std::pair{-step_m, 0.0}, std::pair{0.0, step_s}, std::pair{0.0, -step_s},
                                   std::pair{step_m, step_s}, std::pair{-step_m, -step_s}}) {
      const double val = eval(dm + ddm, ls + dls);
      if (val < best) {
        best = val, dm += ddm, ls += dls, moved = true;
        break;
      }
    }
    if (!moved) step_m *= 0.5, step_s *= 0.5;
  }
  c.carbody_mass_offset_kg = dm;
  c.bending_stiffness_scale = std::exp(ls);
  c.rides = static_cast<int>(rides.size());
  c.neg_log_likelihood = best;
  validate(c, car);
  if (std::fabs(dm) > 0.29 * car.carbody_mass_kg || c.bending_stiffness_scale < 0.61 || c.bending_stiffness_scale > 1.59)
    throw CalibrationError("calibration ran into the physical bounds: the rides do not fit this car class");
  // Segments: each tagged ride's track level under the calibrated car, at its labelled load.
  std::map<std::string, std::vector<double>> levels;
  const CarClass calibrated = apply_calibration(car, c);
  std::vector<double> v_fit(rides.size());
  objective(calibrated, rides, v, noise, &v_fit);
  for (std::size_t i = 0; i < rides.size(); ++i) {
    if (rides[i].segment.empty()) continue;
    EstimatorOptions o;
    o.noise_ug_per_rthz = noise;
    const ModelBank bank(calibrated, bank_key(calibrated, rides[i].summary, o), rides[i].passengers, 1.0, 2);
    double a = 0;
    whittle_neg_log_likelihood(bank, rides[i].summary, rides[i].passengers, v_fit[i], noise, &a);
    levels[rides[i].segment].push_back(std::log(a));
  }
  for (const auto& [id, ls_] : levels) {
    double mean = 0;
    for (double x : ls_) mean += x;
    mean /= static_cast<double>(ls_.size());
    double var = 0;
    for (double x : ls_) var += (x - mean) * (x - mean);
    const double sd = ls_.size() > 1 ? std::max(kMinLevelSd, std::sqrt(var / static_cast<double>(ls_.size() - 1))) : kSingleRideLevelSd;
    c.segments[id] = TrackPrior{mean, sd, static_cast<int>(ls_.size())};
  }
  return c;
}

namespace {
json segments_to_json(const std::map<std::string, TrackPrior>& segments) {
  json j = json::object();
  for (const auto& [id, t] : segments)
    j[id] = {{"log_track_level", t.log_level_mean}, {"log_track_level_sd", t.log_level_sd}, {"rides", t.rides}};
  return j;
}
}  // namespace

json calibration_to_json(const Calibration& c) {
  return {{"car_class", c.car_class},
          {"carbody_mass_offset_kg", std::round(c.carbody_mass_offset_kg * 10) / 10},
          {"bending_stiffness_scale", c.bending_stiffness_scale},
          {"noise_ug_per_rthz", c.noise_ug_per_rthz},
          {"rides", c.rides},
          {"neg_log_likelihood", c.neg_log_likelihood},
          {"segments", segments_to_json(c.segments)}};
}

Calibration calibration_from_json(const json& j) {
  Calibration c;
  try {
    c.car_class = j.at("car_class").get<std::string>();
    c.carbody_mass_offset_kg = j.at("carbody_mass_offset_kg").get<double>();
    c.bending_stiffness_scale = j.at("bending_stiffness_scale").get<double>();
    c.noise_ug_per_rthz = j.value("noise_ug_per_rthz", 150.0);
    c.rides = j.value("rides", 0);
    c.neg_log_likelihood = j.value("neg_log_likelihood", 0.0);
    if (j.contains("segments"))
      for (const auto& [id, t] : j.at("segments").items()) {
        TrackPrior p{t.at("log_track_level").get<double>(), t.at("log_track_level_sd").get<double>(), t.value("rides", 0)};
        if (!std::isfinite(p.log_level_mean) || !(p.log_level_sd > 0) || !std::isfinite(p.log_level_sd))
          throw CalibrationError("calibration: segment '" + id + "' has a non-finite track level or sd <= 0");
        c.segments[id] = p;
      }
  } catch (const json::exception& e) {
    throw CalibrationError(std::string("calibration: ") + e.what());
  }
  return c;
}

Calibration load_calibration_file(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw CalibrationError("cannot open calibration file '" + path + "'");
  try {
    return calibration_from_json(json::parse(f));
  } catch (const json::parse_error& e) {
    throw CalibrationError(path + ": not valid JSON: " + e.what());
  }
}

}  // namespace paxsense::estimate
