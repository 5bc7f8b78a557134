// paxsense model: the 2-DOF transfer function or the half-car acceleration PSD at given frequencies.
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

#include "common/track/track_psd.hpp"
#include "common/vehicle/half_car.hpp"
#include "common/vehicle/two_dof.hpp"
#include "tools/cli.hpp"

namespace paxsense::cli {

namespace {
std::vector<double> parse_freqs(const std::string& s) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !(v > 0) || !std::isfinite(v)) throw UsageError("--freqs must be positive numbers, got '" + item + "'");
    out.push_back(v);
  }
  if (out.empty()) throw UsageError("--freqs needs at least one frequency");
  return out;
}
}  // namespace

int run_model(int argc, char** argv) {
  Flags f("paxsense model --kind two-dof|half-car [options] --freqs F1,F2,...",
          "two-dof: CSV frequency_hz,magnitude,phase_deg of Z_carbody/Z_track.\n"
          "half-car: CSV frequency_hz,accel_psd, the vertical acceleration PSD in (m/s^2)^2/Hz at a point of the body.");
  f.value("kind", "two-dof|half-car", "model")
      .value("car-class", "NAME|FILE", "car class (default: two-dof-report for two-dof, metro-zhou2009 for half-car)")
      .value("passengers", "N", "passengers on board", "0")
      .value("position-m", "X", "half-car: point along the body from its centre", "0")
      .value("speed-kmh", "V", "half-car: speed", "50")
      .value("track-class", "C", "half-car: FRA track class 1-6", "4")
      .value("freqs", "F1,F2,...", "frequencies in Hz");
  if (!parse_or_help(f, argc, argv)) return 0;
  const std::string kind = f.get("kind");
  if (kind != "two-dof" && kind != "half-car") throw UsageError("--kind must be two-dof or half-car");
  if (!f.has("freqs")) throw UsageError("--freqs is required");
  const auto freqs = parse_freqs(f.get("freqs"));
  try {
    const double n = f.number("passengers", 0);
    if (n < 0 || n > 5000) throw UsageError("--passengers must be 0-5000");
    const CarClass car = resolve_car_class(f.get("car-class", kind == "two-dof" ? "two-dof-report" : kDefaultCarClass));
    if (kind == "two-dof") {
      vehicle::TwoDofModel m(car, n);
      std::printf("frequency_hz,magnitude,phase_deg\n");
      for (double fr : freqs) {
        const auto h = m.transfer(fr);
        std::printf("%.6g,%.10g,%.6f\n", fr, std::abs(h), std::arg(h) * 180.0 / std::numbers::pi);
      }
      return 0;
    }
    if (car.model != VehicleModel::kHalfCar) throw UsageError("car class '" + car.name + "' is not a half_car class");
    const double x = f.number("position-m", 0), v = f.number("speed-kmh", 50) / 3.6;
    if (std::fabs(x) > car.carbody_length_m / 2) throw UsageError("--position-m is off the carbody");
    if (!(v > 0)) throw UsageError("--speed-kmh must be > 0");
    const auto t = track::TrackSpectrum::fra(static_cast<int>(f.integer("track-class", 4)));
    vehicle::HalfCarModel m(car, n);
    std::printf("frequency_hz,accel_psd\n");
    for (double fr : freqs) std::printf("%.6g,%.10g\n", fr, m.acceleration_psd(fr, x, v, t));
  } catch (const FlagError& e) {
    throw UsageError(e.what());
  } catch (const CarClassError& e) {
    throw UsageError(e.what());
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  return 0;
}

}  // namespace paxsense::cli
