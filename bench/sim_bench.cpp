// Simulator speed: simulated seconds per wall second for one car at 100 Hz (target >= 10 000x).
#include <chrono>
#include <cstdio>

#include "common/sim/line.hpp"
#include "common/sim/line_simulator.hpp"
#include "common/vehicle/car_class.hpp"

int main() {
  using namespace paxsense;
  const CarClass car = builtin_car_class("metro-zhou2009");
  const sim::Line line = sim::random_line(42, 40, car.rated_capacity());
  // The first pass pays one-time costs (FFTW planning for the profile sizes, first-touch page
  // faults); each configuration is run twice and the second is reported.
  for (int substeps : {4, 4, 3, 3, 1, 1}) {
    sim::SimOptions o;
    o.substeps = substeps;
    const auto t0 = std::chrono::steady_clock::now();
    sim::LineSimulator s(car, line, o);
    ImuSample x;
    double sink = 0;
    std::size_t n = 0;
    while (s.next(&x)) sink += x.accel_g[2], ++n;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    static int pass = 0;
    if (pass++ % 2 == 0) continue;
    std::printf("simulator, %d substeps: %.0f simulated s (%zu samples at 100 Hz, %zu rides) in %.3f s wall: %.0fx real time%s\n",
                substeps, s.duration_s(), n, s.truth().size(), wall, s.duration_s() / wall, sink == 0 ? " (?)" : "");
  }
  return 0;
}
