#include "common/estimate/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <map>
#include <optional>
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

// −ℓ of one labelled ride at its labelled load under `car` (the class with a trial calibration),
// its speed refined locally around v0 (golden section within ±0.4 %), the speed found in *v_out.
// On a two-point bank of the car at the label, not on the class's bank through the
// ClassLoadMap as the table search models a calibrated car: the map holds the bending mode
// exactly and the other modes only nearly, and the labelled rides separate mass from stiffness
// by little more than that (along the ridge of the fit the mapped objective, its loads
// interpolated on the class bank's 2-passenger grid, was not even convex: the Hessian of the
// first test in tests/common/estimate/calibration_test.cpp came out indefinite).
double ride_objective(const CarClass& car, const LabelledRide& ride, double v0, const EstimatorOptions& o, double* v_out) {
  const ModelBank bank(car, bank_key(car, ride.summary, o), ride.passengers, 1.0, 2);
  auto nll = [&](double v) {
    return whittle_neg_log_likelihood(bank, ride.summary, ride.passengers, v, o.noise_ug_per_rthz, o.ramp_accel_mps2);
  };
  const double r = 0.6180339887498949;
  double a = v0 * 0.996, b = v0 * 1.004, c = b - r * (b - a), d = a + r * (b - a);
  double fc = nll(c), fd = nll(d);
  for (int it = 0; it < 12; ++it) {
    if (fc < fd) {
      b = d, d = c, fd = fc, c = b - r * (b - a);
      fc = nll(c);
    } else {
      a = c, c = d, fc = fd, d = a + r * (b - a);
      fd = nll(d);
    }
  }
  if (v_out) *v_out = fc < fd ? c : d;
  return std::min(fc, fd);
}

// Σ over rides of ride_objective.
double objective(const CarClass& car, const std::vector<LabelledRide>& rides, const std::vector<double>& v0, const EstimatorOptions& o) {
  double total = 0;
  for (std::size_t i = 0; i < rides.size(); ++i) total += ride_objective(car, rides[i], v0[i], o, nullptr);
  return total;
}

// Each ride's speed from the estimator's full search under the class with calibration `cal` (none:
// the class), its load held near the label by a prior of sd `load_sd` passengers (ride i's speed
// in v[i]). The table search runs on the class's table (Estimator's calibrated constructor); a
// calibration beyond that table's loads is searched exactly (18-90 ms a ride) instead, which
// builds no speed table: an intermediate fit would otherwise put a table of its own (69 MB,
// about 1 s) into the shared table cache, where the server keeps the tables of the cars it
// estimates.
void search_speeds(const CarClass& cls, const std::optional<Calibration>& cal, const std::vector<LabelledRide>& rides, const EstimatorOptions& o,
                   double load_sd, std::vector<double>* v, std::vector<double>* inflation = nullptr) {
  EstimatorOptions eo = o;
  std::optional<Estimator> est;
  if (!cal)
    est.emplace(cls, eo);
  else if (class_table_map(cls, *cal))
    est.emplace(cls, *cal, eo);
  else
    eo.search = EstimatorOptions::Search::kExact, est.emplace(apply_calibration(cls, *cal), eo);
  for (std::size_t i = 0; i < rides.size(); ++i) {
    try {
      const Estimate e = est->estimate(rides[i].summary, Prior{rides[i].passengers, load_sd});
      (*v)[i] = e.speed_kmh / 3.6;
      // The fit's variance inflation, and for a whole ride's spectrum the estimator's factor for
      // its unlike ramp and cruise segments (EstimatorOptions::interval_whole_ride_factor).
      if (inflation) (*inflation)[i] = e.variance_inflation * (rides[i].summary.cruise_only ? 1.0 : eo.interval_whole_ride_factor);
    } catch (const EstimateError& e) {
      throw CalibrationError("ride " + std::to_string(i + 1) + ": " + e.what());
    }
  }
}
}  // namespace

EstimatorOptions calibrated_options(const Calibration& c, EstimatorOptions base) {
  base.noise_ug_per_rthz = c.noise_ug_per_rthz;
  base.calibration_uncertainty = {c.mass_offset_sd_kg, c.log_stiffness_sd, c.mass_stiffness_correlation};
  return base;
}

Calibration calibrate(const CarClass& car, const std::vector<LabelledRide>& rides, const EstimatorOptions& opt) {
  const double noise = opt.noise_ug_per_rthz;
  if (rides.size() < 2) throw CalibrationError("calibration needs at least 2 labelled rides (an empty one and a counted one)");
  std::set<long> loads;
  for (const auto& r : rides) {
    if (!(r.passengers >= 0 && r.passengers <= 400)) throw CalibrationError("labelled passengers must be 0-400");
    loads.insert(std::lround(r.passengers));
  }
  if (loads.size() < 2) throw CalibrationError("labelled rides must have at least two different passenger counts");
  // Speeds: the wheel-delay comb has near-equal fits at other speeds, and one ride fitted at a
  // wrong speed pulls the fit along the mass–stiffness ridge (seen: +2 t, EI ×1.09 for a car of
  // −1 t, ×1.02 from one empty ride at 66.8 km/h instead of 72.8). So each ride's speed is
  // searched with its load held near the label (a prior of sd kClassLoadSd under the class,
  // which differs from the car by up to a few tens of passengers' mass), the parameters fitted,
  // the speeds searched again under the fitted car (sd kFittedLoadSd), a ride's new speed kept
  // only where it fits that ride better, and the parameters fitted again while speeds change.
  constexpr double kClassLoadSd = 30, kFittedLoadSd = 5;
  std::vector<double> v(rides.size());
  search_speeds(car, std::nullopt, rides, opt, kClassLoadSd, &v);
  Calibration c;
  c.car_class = car.name;
  c.noise_ug_per_rthz = noise;
  // The calibration with mass offset dm and EI scale e^ls.
  auto cal_at = [&](double dm, double ls) {
    Calibration t = c;
    t.carbody_mass_offset_kg = dm;
    t.bending_stiffness_scale = std::exp(ls);
    return t;
  };
  auto eval = [&](double dm, double ls) {
    if (std::fabs(dm) > 0.3 * car.carbody_mass_kg || std::exp(ls) < 0.6 || std::exp(ls) > 1.6) return 1e300;
    return objective(apply_calibration(car, cal_at(dm, ls)), rides, v, opt);
  };
  // Coordinate search over (mass offset, ln EI scale), shrinking steps.
  double dm = 0, ls = 0, best = 0;
  auto fit = [&](double step_m, double step_s) {
    best = eval(dm, ls);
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
  };
  fit(0.04 * car.carbody_mass_kg, 0.04);
  std::vector<double> inflation(rides.size(), 1.0);
  for (int pass = 0; pass < 3; ++pass) {
    const Calibration fitted = cal_at(dm, ls);
    const CarClass fitted_car = apply_calibration(car, fitted);
    std::vector<double> w(rides.size());
    search_speeds(car, fitted, rides, opt, kFittedLoadSd, &w, &inflation);
    bool changed = false;
    for (std::size_t i = 0; i < rides.size(); ++i) {
      if (std::fabs(w[i] - v[i]) < 0.004 * v[i]) continue;  // within the local refinement's reach
      if (ride_objective(fitted_car, rides[i], w[i], opt, nullptr) < ride_objective(fitted_car, rides[i], v[i], opt, nullptr))
        v[i] = w[i], changed = true;
    }
    if (!changed) break;
    fit(0.04 * car.carbody_mass_kg, 0.04);
  }
  c.carbody_mass_offset_kg = dm;
  c.bending_stiffness_scale = std::exp(ls);
  c.rides = static_cast<int>(rides.size());
  // The fit's uncertainty: the inverse Hessian of the summed −ℓ in (mass offset, ln EI) by central
  // differences, times the rides' mean variance inflation F (the Welch bins are correlated, as
  // for a single estimate: whittle_inflation.hpp). `best` is the objective at (dm, ls) under the
  // current speeds: the last fit ran with them (a pass that changes a speed fits again).
  {
    const double hm = 0.005 * car.carbody_mass_kg, hs = 0.003;
    const double f0 = best;
    const double fmp = eval(dm + hm, ls), fmm = eval(dm - hm, ls), fsp = eval(dm, ls + hs), fsm = eval(dm, ls - hs);
    const double fpp = eval(dm + hm, ls + hs), fpm = eval(dm + hm, ls - hs), fmp2 = eval(dm - hm, ls + hs), fmm2 = eval(dm - hm, ls - hs);
    const double hmm = (fmp - 2 * f0 + fmm) / (hm * hm), hss = (fsp - 2 * f0 + fsm) / (hs * hs);
    const double hms = (fpp - fpm - fmp2 + fmm2) / (4 * hm * hs);
    const double det = hmm * hss - hms * hms;
    if (!(hmm > 0 && hss > 0 && det > 0))
      throw CalibrationError("the labelled rides do not determine the car's mass and stiffness apart (the likelihood is not curved at the fit): "
                             "add rides at other loads, one of them empty");
    double f_mean = 0;
    for (double f : inflation) f_mean += f / static_cast<double>(inflation.size());
    const double vm = f_mean * hss / det, vs = f_mean * hmm / det, cms = -f_mean * hms / det;
    c.mass_offset_sd_kg = std::sqrt(vm);
    c.log_stiffness_sd = std::sqrt(vs);
    c.mass_stiffness_correlation = std::clamp(cms / std::sqrt(vm * vs), -1.0, 1.0);
  }
  c.neg_log_likelihood = best;
  validate(c, car);
  if (std::fabs(dm) > 0.29 * car.carbody_mass_kg || c.bending_stiffness_scale < 0.61 || c.bending_stiffness_scale > 1.59)
    throw CalibrationError("calibration ran into the physical bounds: the rides do not fit this car class");
  // Segments: each tagged ride's track level under the calibrated car, at its labelled load (its
  // speed refined by ride_objective).
  std::map<std::string, std::vector<double>> levels;
  const CarClass calibrated = apply_calibration(car, c);
  for (std::size_t i = 0; i < rides.size(); ++i) {
    if (rides[i].segment.empty()) continue;
    double v_fit = 0;
    ride_objective(calibrated, rides[i], v[i], opt, &v_fit);
    const ModelBank bank(calibrated, bank_key(calibrated, rides[i].summary, opt), rides[i].passengers, 1.0, 2);
    double a = 0;
    whittle_neg_log_likelihood(bank, rides[i].summary, rides[i].passengers, v_fit, noise, opt.ramp_accel_mps2, &a);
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
          {"carbody_mass_offset_sd_kg", std::round(c.mass_offset_sd_kg * 10) / 10},
          {"bending_stiffness_log_sd", c.log_stiffness_sd},
          {"mass_stiffness_correlation", c.mass_stiffness_correlation},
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
    c.mass_offset_sd_kg = j.value("carbody_mass_offset_sd_kg", 0.0);
    c.log_stiffness_sd = j.value("bending_stiffness_log_sd", 0.0);
    c.mass_stiffness_correlation = j.value("mass_stiffness_correlation", 0.0);
    if (!(c.mass_offset_sd_kg >= 0) || !(c.log_stiffness_sd >= 0) || !(std::fabs(c.mass_stiffness_correlation) <= 1))
      throw CalibrationError("calibration: uncertainty fields must be sds >= 0 and a correlation in [-1, 1]");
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
