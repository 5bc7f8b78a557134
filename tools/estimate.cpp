// paxsense estimate: passengers per ride of a log, through the same pipeline the agent and the
// server use (segmenter → Welch → summary → wire codec → estimator).
#include <iostream>
#include <nlohmann/json.hpp>

#include "common/estimate/calibration.hpp"
#include "common/estimate/estimator.hpp"
#include "common/summary/codec.hpp"
#include "common/summary/ride_summarizer.hpp"
#include "tools/cli.hpp"
#include "tools/ride_summaries.hpp"

namespace paxsense::cli {

int run_estimate(int argc, char** argv) {
  Flags f("paxsense estimate [--car-class F] [--calibration F] [--segment ID] [--position-m X] [--noise-ug D] [FILE|-]",
          "Estimates the passengers of every ride in a CSV log: JSON {\"rides\":[{start_s, end_s, passengers,\n"
          "passengers_low, passengers_high (95 %), load_percent, occupancy_status, speed_kmh, n_avg, cruise_only,\n"
          "variance_inflation (F: how much the Welch bins' correlation widens the interval), calibration_sd (the\n"
          "calibration's own uncertainty at this load, passengers; 0 without one), deviance_per_bin (how well the\n"
          "model explains the ride's spectrum: about 1 where it holds) and poor_fit (true far above that: a warning\n"
          "goes to stderr, and the estimate is not to be trusted)}]}.\n"
          "The estimate is made from the decoded wire-format summary, exactly as the server makes it; each ride\n"
          "after the first takes the previous ride's estimate as a broad prior (sd = half the rated capacity).\n"
          "--segment ID: the log's rides ran on track segment ID, whose track level the calibration learned from\n"
          "labelled rides (paxsense calibrate, labels with a segment column); it sharpens the estimates.");
  f.value("car-class", "NAME|FILE", "car class", kDefaultCarClass)
      .value("calibration", "FILE", "the car's calibration (from paxsense calibrate)")
      .value("segment", "ID", "track segment of the log's rides (needs --calibration with that segment)")
      .value("position-m", "X", "sensor position from the body centre (m)", "0")
      .value("noise-ug", "D", "sensor noise density, ug/sqrt(Hz)", "150")
      .value("nperseg", "N", "Welch segment length", "1024");
  add_service_accel_flag(f);
  if (!parse_or_help(f, argc, argv)) return 0;
  const auto samples = read_log(input_path(f));
  CarClass car;
  estimate::EstimatorOptions eo;
  SummarizerOptions so;
  try {
    car = resolve_car_class(f.get("car-class"));
    eo.noise_ug_per_rthz = f.number("noise-ug", 150);
    eo.ramp_accel_mps2 = service_accel(f);
    so.position_m = f.number("position-m", 0);
    so.nperseg = static_cast<std::size_t>(f.integer("nperseg", 1024));
  } catch (const std::exception& e) {
    throw UsageError(e.what());
  }
  if (car.model != VehicleModel::kHalfCar) throw UsageError("car class '" + car.name + "' is not a half_car class");
  std::optional<estimate::TrackPrior> track;
  std::optional<estimate::Calibration> calibration;
  const CarClass cls = car;
  if (f.has("segment") && !f.has("calibration")) throw UsageError("--segment needs --calibration (the segment's track level is learned there)");
  if (f.has("calibration")) {
    try {
      const auto cal = estimate::load_calibration_file(f.get("calibration"));
      car = estimate::apply_calibration(car, cal);
      calibration = cal;
      const double noise = eo.noise_ug_per_rthz;
      eo = estimate::calibrated_options(cal, eo);
      if (f.has("noise-ug")) eo.noise_ug_per_rthz = noise;
      if (f.has("segment")) {
        const auto it = cal.segments.find(f.get("segment"));
        if (it == cal.segments.end()) {
          std::string known;
          for (const auto& [id, t] : cal.segments) known += (known.empty() ? "" : ", ") + id;
          throw UsageError("segment '" + f.get("segment") + "' is not in the calibration (" +
                           (known.empty() ? std::string("it has no segments: calibrate with a segment column") : "segments: " + known) + ")");
        }
        track = it->second;
      }
    } catch (const estimate::CalibrationError& e) {
      throw UsageError(e.what());
    }
  }
  if (std::fabs(so.position_m) > car.carbody_length_m / 2) throw UsageError("--position-m is off the carbody");
  // A calibrated car on its class's table (estimator.hpp).
  const estimate::Estimator est = calibration ? estimate::Estimator(cls, *calibration, eo) : estimate::Estimator(car, eo);
  nlohmann::json rides = nlohmann::json::array();
  std::string failure;
  // Passengers change only at stops: the previous ride's estimate is a broad prior for the next.
  std::optional<estimate::Prior> prior;
  for (const RideOutput& r : ride_summaries(samples, so.position_m, so.nperseg)) {
    try {
      const auto e = est.estimate(r.summary, prior, track);
      prior = estimate::Prior{e.passengers, 0.5 * car.rated_capacity()};
      auto r1 = [](double v) { return std::round(v * 10) / 10; };
      rides.push_back({{"start_s", r.start_s}, {"end_s", r.end_s}, {"passengers", r1(e.passengers)}, {"passengers_low", r1(e.passengers_low)},
                       {"passengers_high", r1(e.passengers_high)}, {"load_percent", r1(e.load_percent)},
                       {"occupancy_status", estimate::to_string(e.status)}, {"speed_kmh", r1(e.speed_kmh)}, {"n_avg", e.n_avg},
                       {"cruise_only", r.summary.cruise_only}, {"variance_inflation", std::round(e.variance_inflation * 100) / 100},
                       {"calibration_sd", r1(e.calibration_sd)}, {"deviance_per_bin", std::round(e.deviance_per_bin * 100) / 100},
                       {"poor_fit", e.poor_fit}});
      if (e.poor_fit)
        std::cerr << "paxsense estimate: the ride at " << r.start_s << "-" << r.end_s << " s fits the model poorly (deviance "
                  << std::round(e.deviance_per_bin * 10) / 10
                  << " per bin, about 1 where the model holds): check --position-m, --noise-ug and --car-class or --calibration; "
                     "its estimate is not to be trusted\n";
    } catch (const estimate::EstimateError& e) {
      failure = e.what();
    }
  }
  if (rides.empty()) throw UsageError(failure.empty() ? "no ride found in the log" : "no ride could be estimated: " + failure);
  nlohmann::json out{{"rides", rides}, {"car_class", car.name}};
  if (track) out["segment"] = f.get("segment");
  std::cout << out.dump(2) << "\n";
  return 0;
}

}  // namespace paxsense::cli
