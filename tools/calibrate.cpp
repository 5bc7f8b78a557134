// paxsense calibrate: fit a car's calibration from labelled rides (one ride per log file).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/estimate/calibration.hpp"
#include "common/io/csv_log.hpp"
#include "tools/cli.hpp"
#include "tools/ride_summaries.hpp"

namespace paxsense::cli {

int run_calibrate(int argc, char** argv) {
  Flags f("paxsense calibrate [--car-class F] --labels LABELS.csv --out CAL.json",
          "Fits the car's carbody mass offset and bending-stiffness scale by maximum likelihood from labelled rides.\n"
          "LABELS.csv has the header file,passengers or file,passengers,segment, one ride per file,\n"
          "paths relative to the labels file. Use an empty run and counted runs at different loads. Rides with a\n"
          "segment teach the calibration that segment's track level (paxsense estimate --segment ID uses it).");
  f.value("car-class", "NAME|FILE", "car class", kDefaultCarClass)
      .value("labels", "FILE", "labels CSV")
      .value("out", "FILE", "calibration JSON to write")
      .value("position-m", "X", "sensor position from the body centre (m)", "0")
      .value("noise-ug", "D", "sensor noise density, ug/sqrt(Hz)", "150");
  add_service_accel_flag(f);
  if (!parse_or_help(f, argc, argv)) return 0;
  if (!f.has("labels") || !f.has("out")) throw UsageError("--labels and --out are required");
  CarClass car;
  double pos = 0;
  estimate::EstimatorOptions eo;
  try {
    car = resolve_car_class(f.get("car-class"));
    pos = f.number("position-m", 0);
    eo.noise_ug_per_rthz = f.number("noise-ug", 150);
  } catch (const std::exception& e) {
    throw UsageError(e.what());
  }
  eo.ramp_accel_mps2 = service_accel(f);
  const std::filesystem::path labels = f.get("labels");
  std::ifstream in(labels);
  if (!in) throw UsageError("cannot open labels file '" + labels.string() + "'");
  std::string line;
  if (!std::getline(in, line)) throw UsageError(labels.string() + ": empty; the header must be file,passengers[,segment]");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != "file,passengers" && line != "file,passengers,segment")
    throw UsageError(labels.string() + ": header must be file,passengers or file,passengers,segment, got '" + line + "'");
  const bool has_segment = line == "file,passengers,segment";
  std::vector<estimate::LabelledRide> rides;
  int lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string file, pax, segment, extra;
    std::getline(ss, file, ',');
    std::getline(ss, pax, ',');
    if (has_segment) std::getline(ss, segment, ',');
    if (std::getline(ss, extra, ','))
      throw UsageError(labels.string() + ": line " + std::to_string(lineno) + ": more columns than the header");
    char* end = nullptr;
    const double n = std::strtod(pax.c_str(), &end);
    if (file.empty() || pax.empty() || *end != '\0' || !(n >= 0))
      throw UsageError(labels.string() + ": line " + std::to_string(lineno) + ": expected file,passengers");
    const std::filesystem::path path = labels.parent_path() / file;
    if (!std::filesystem::exists(path)) throw UsageError(labels.string() + ": line " + std::to_string(lineno) + ": no such file '" + path.string() + "'");
    const auto found = ride_summaries(read_log(path.string()), pos, 1024);
    if (found.size() != 1)
      throw UsageError(path.string() + ": expected exactly one ride, found " + std::to_string(found.size()));
    rides.push_back({found[0].summary, n, segment});
  }
  try {
    const auto cal = estimate::calibrate(car, rides, eo);
    std::ofstream out(f.get("out"));
    if (!out) throw UsageError("cannot write '" + f.get("out") + "'");
    out << estimate::calibration_to_json(cal).dump(2) << "\n";
    std::cout << estimate::calibration_to_json(cal).dump() << "\n";
  } catch (const estimate::CalibrationError& e) {
    throw UsageError(e.what());
  }
  return 0;
}

}  // namespace paxsense::cli
