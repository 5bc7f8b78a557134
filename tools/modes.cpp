// paxsense modes: every mode of the half-car model for a load.
#include <cstdio>

#include "common/vehicle/half_car.hpp"
#include "tools/cli.hpp"

namespace paxsense::cli {

int run_modes(int argc, char** argv) {
  Flags f("paxsense modes [--car-class F] --passengers N",
          "Modal analysis of the half-car (from the eigenvalues of its state matrix): CSV mode,frequency_hz,damping_ratio,\n"
          "ascending in frequency.");
  f.value("car-class", "NAME|FILE", "car class", kDefaultCarClass).value("passengers", "N", "passengers on board", "0");
  if (!parse_or_help(f, argc, argv)) return 0;
  if (!f.positional().empty()) throw UsageError("unexpected argument '" + f.positional()[0] + "'");
  double n = 0;
  CarClass car;
  try {
    n = f.number("passengers", 0);
    car = resolve_car_class(f.get("car-class"));
  } catch (const std::exception& e) {
    throw UsageError(e.what());
  }
  if (n < 0 || n > 5000) throw UsageError("--passengers must be 0-5000");
  if (car.model != VehicleModel::kHalfCar) throw UsageError("car class '" + car.name + "' is not a half_car class");
  vehicle::HalfCarModel m(car, n);
  std::printf("mode,frequency_hz,damping_ratio\n");
  for (const auto& md : m.modes()) std::printf("%s,%.6f,%.6f\n", md.name.c_str(), md.frequency_hz, md.damping_ratio);
  return 0;
}

}  // namespace paxsense::cli
