// paxsense simulate: one ride (or a --line of rides) through the half-car simulator → CSV log.
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "common/io/csv_log.hpp"
#include "common/sim/line_simulator.hpp"
#include "common/vehicle/car_class.hpp"
#include "tools/cli.hpp"

namespace paxsense::cli {

int run_simulate(int argc, char** argv) {
  Flags f("paxsense simulate [options] --out FILE",
          "Simulates a car riding over a realised FRA track with the half-car model and an LSM9DS1-like IMU,\n"
          "and writes the CSV log (time_s, accel in g with +1 g on z, gyro in dps).");
  f.value("car-class", "NAME|FILE", "car class", kDefaultCarClass)
      .value("passengers", "N", "passengers on board", "0")
      .value("speed-kmh", "V", "cruise speed", "60")
      .value("track-class", "C", "FRA track class 1-6", "4")
      .value("segment-seed", "S", "track realisation seed (same seed, same track)", "1")
      .value("length-m", "L", "ride length", "1500")
      .value("dwell-s", "T", "stop before and after the ride", "20")
      .value("fs", "HZ", "sample rate", "100")
      .value("position", "center|bogie|X", "sensor position: centre, above bogie 1, or X m from the centre", "center")
      .value("noise-ug", "D", "accelerometer noise density, ug/sqrt(Hz)", "150")
      .value("seed", "R", "IMU noise and disturbance seed", "1")
      .value("line", "FILE", "run a multi-station line (JSON) instead of one ride")
      .value("truth", "FILE", "also write the true ride times and loads as JSON")
      .value("out", "FILE", "output CSV ('-' for stdout)", "-");
  if (!parse_or_help(f, argc, argv)) return 0;
  if (!f.positional().empty()) throw UsageError("unexpected argument '" + f.positional()[0] + "'");
  CarClass car;
  try {
    car = resolve_car_class(f.get("car-class"));
  } catch (const CarClassError& e) {
    throw UsageError(e.what());
  }
  sim::Line line;
  try {
    if (f.has("line")) {
      line = sim::load_line_file(f.get("line"));
    } else {
      sim::Segment s;
      s.passengers = static_cast<int>(f.integer("passengers", 0));
      s.cruise_kmh = f.number("speed-kmh", 60);
      s.track_class = static_cast<int>(f.integer("track-class", 4));
      s.segment_seed = static_cast<std::uint64_t>(f.integer("segment-seed", 1));
      s.length_m = f.number("length-m", 1500);
      nlohmann::json j{{"dwell_s", f.number("dwell-s", 20)}, {"segments", nlohmann::json::array()}};
      j["segments"].push_back({{"length_m", s.length_m}, {"track_class", s.track_class}, {"segment_seed", s.segment_seed},
                               {"cruise_kmh", s.cruise_kmh}, {"passengers", s.passengers}});
      line = sim::line_from_json(j);
    }
  } catch (const FlagError& e) {
    throw UsageError(e.what());
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  sim::SimOptions o;
  o.fs_hz = f.number("fs", 100);
  const std::string pos = f.get("position");
  if (pos == "center" || pos == "centre") o.sensor_x_m = 0;
  else if (pos == "bogie") o.sensor_x_m = car.bogie_half_distance_m;
  else {
    try {
      o.sensor_x_m = std::stod(pos);
    } catch (...) {
      throw UsageError("--position must be center, bogie or a number of metres");
    }
  }
  o.imu.accel_noise_ug_per_rthz = f.number("noise-ug", 150);
  o.seed = static_cast<std::uint64_t>(f.integer("seed", 1));
  std::unique_ptr<sim::LineSimulator> sim;
  try {
    sim = std::make_unique<sim::LineSimulator>(car, line, o);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  const std::string out_path = f.get("out");
  std::ofstream file;
  std::ostream* out = &std::cout;
  if (out_path != "-") {
    file.open(out_path);
    if (!file) throw UsageError("cannot write '" + out_path + "'");
    out = &file;
  }
  write_csv_header(*out, true, false);
  ImuSample s;
  while (sim->next(&s)) write_csv_sample(*out, s, true, false);
  out->flush();
  if (!*out) throw std::runtime_error("write failed for '" + out_path + "'");
  if (f.has("truth")) {
    nlohmann::json t = nlohmann::json::array();
    for (const auto& r : sim->truth())
      t.push_back({{"start_s", r.start_s}, {"end_s", r.end_s}, {"cruise_start_s", r.cruise_start_s},
                   {"cruise_end_s", r.cruise_end_s}, {"cruise_kmh", r.cruise_mps * 3.6}, {"passengers", r.passengers},
                   {"track_class", r.track_class}, {"length_m", r.length_m}});
    std::ofstream tf(f.get("truth"));
    if (!tf) throw UsageError("cannot write '" + f.get("truth") + "'");
    tf << nlohmann::json{{"rides", t}, {"sensor_x_m", o.sensor_x_m}, {"fs_hz", o.fs_hz}, {"car_class", car.name}}.dump(2) << "\n";
  }
  return 0;
}

}  // namespace paxsense::cli
