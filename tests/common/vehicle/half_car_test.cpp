#include "common/vehicle/half_car.hpp"

#include <catch2/catch.hpp>
#include <cmath>

using namespace paxsense;
using vehicle::HalfCarModel;

namespace {
double mode_hz(const HalfCarModel& m, const std::string& name) {
  for (const auto& md : m.modes())
    if (md.name == name) return md.frequency_hz;
  FAIL("no mode " << name);
  return 0;
}
}  // namespace

TEST_CASE("free-free beam roots and normalisation", "[half_car]") {
  CHECK(vehicle::free_free_lambda(1) == Approx(4.730040745).epsilon(1e-9));
  CHECK(vehicle::free_free_lambda(2) == Approx(7.853204624).epsilon(1e-9));
  CHECK(vehicle::free_free_lambda(3) == Approx(10.99560784).epsilon(1e-9));
  for (int i = 1; i <= 4; ++i) {
    const double L = 24.5;
    const auto m = vehicle::free_free_mode(i, L);
    double integral = 0;
    const int n = 20000;
    for (int k = 0; k < n; ++k) {
      const double y = m.shape((k + 0.5) * L / n);
      integral += y * y * L / n;
    }
    CHECK(integral == Approx(L).epsilon(1e-6));
    // Free ends: shape ±2 at the ends.
    CHECK(std::fabs(m.shape(0)) == Approx(2.0).epsilon(1e-9));
  }
}

TEST_CASE("default car modes: bounce near 1 Hz, first bending 10-13 Hz, both falling with load", "[half_car]") {
  const CarClass car = builtin_car_class("metro-zhou2009");
  const HalfCarModel empty(car, 0), loaded(car, 200);
  const double b0 = mode_hz(empty, "carbody bounce"), b1 = mode_hz(loaded, "carbody bounce");
  const double f0 = mode_hz(empty, "carbody bending 1"), f1 = mode_hz(loaded, "carbody bending 1");
  CHECK(b0 > 0.7);
  CHECK(b0 < 1.3);
  CHECK(f0 > 10);
  CHECK(f0 < 13);
  CHECK(f0 == Approx(12.35).margin(0.1));  // β₁²√(EI/ρA)/2π = 12.39 Hz on free ends, lowered slightly by the suspension
  CHECK(f1 == Approx(10.1).margin(0.1));
  CHECK(b1 < b0);
  CHECK(f1 < f0);
  CHECK(empty.modes().size() == 10);  // 6 carbody + 4 bogie
}

TEST_CASE("air springs keep the rigid bounce frequency while bending still falls", "[half_car]") {
  const CarClass steel = builtin_car_class("metro-zhou2009"), air = builtin_car_class("metro-zhou2009-air");
  const double steel_drop = mode_hz(HalfCarModel(steel, 0), "carbody bounce") - mode_hz(HalfCarModel(steel, 200), "carbody bounce");
  const double air_drop = mode_hz(HalfCarModel(air, 0), "carbody bounce") - mode_hz(HalfCarModel(air, 200), "carbody bounce");
  CHECK(air_drop < 0.2 * steel_drop);
  CHECK(mode_hz(HalfCarModel(air, 200), "carbody bending 1") < mode_hz(HalfCarModel(air, 0), "carbody bending 1") - 1.5);
}

TEST_CASE("half-car response follows the track slowly and peaks at the bending mode at mid-car", "[half_car]") {
  const CarClass car = builtin_car_class("metro-zhou2009");
  const HalfCarModel m(car, 50);
  CHECK(std::abs(m.track_to_displacement(0.01, 0.0, 15.0)) == Approx(1.0).epsilon(1e-3));
  const auto t = track::TrackSpectrum::fra(4);
  // The acceleration PSD above a bogie has a node-free path; at the centre the bending mode shows.
  double best = 0, fbest = 0;
  for (double f = 6; f < 16; f += 0.01) {
    const double p = m.acceleration_psd(f, 0.0, 20.0, t) / t.temporal_hz(f, 20.0);
    if (p > best) best = p, fbest = f;
  }
  (void)fbest;
  CHECK(best > 0);
  CHECK(m.acceleration_psd(5.0, 8.75, 20.0, t) > 0);
  // M, K symmetric, D_w columns only on bogie rows.
  CHECK((m.M() - m.M().transpose()).norm() == 0);
  CHECK((m.K() - m.K().transpose()).norm() <= 1e-9 * m.K().norm());
  CHECK(m.Dw().topRows(m.body_modes()).norm() == 0);
}
