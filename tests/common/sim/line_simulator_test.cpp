#include "common/sim/line_simulator.hpp"

#include <catch2/catch.hpp>
#include <cmath>

#include "common/dsp/welch.hpp"
#include "common/vehicle/half_car.hpp"

using namespace paxsense;

namespace {
// Welch PSD of vertical acceleration over the cruise part of a long constant-speed ride,
// compared with the analytic PSD in 1 Hz bands.
void check_against_model(const CarClass& car, int passengers, double x_m, double kmh, int track_class) {
  sim::Line line;
  line.dwell_s = 5;
  line.segments.push_back({26000.0, track_class, 77, kmh, passengers});
  sim::SimOptions o;
  o.sensor_x_m = x_m;
  o.imu.accel_noise_ug_per_rthz = 0;
  o.imu.accel_bias_mg = 0;
  o.imu.quantise = false;
  o.dwell_disturbances = false;
  sim::LineSimulator s(car, line, o);
  const auto& tr = s.truth()[0];
  dsp::WelchAccumulator w({o.fs_hz, 1024, -1});
  ImuSample x;
  while (s.next(&x))
    if (x.time_s > tr.cruise_start_s + 5 && x.time_s < tr.cruise_end_s) w.push((x.accel_g[2] - 1.0) * kStandardGravity);
  const auto p = w.psd();
  const auto f = w.frequencies();
  const double K = static_cast<double>(w.segments());
  REQUIRE(K > 250);
  const vehicle::HalfCarModel m(car, passengers);
  const auto t = track::TrackSpectrum::fra(track_class);
  const double v = kmh / 3.6;
  // Bands of 10 bins: the relative std of a band mean is about 1/sqrt(K · 10 / 1.5) (Hann
  // neighbours are correlated); allow 4.5 of those (plus 2 % for the band-edge leakage and the
  // finite track realisation).
  const double tol = 4.5 / std::sqrt(K * 10 / 1.5) + 0.02;
  int bands = 0;
  for (std::size_t k0 = 6; f[k0 + 10] <= 20.0; k0 += 10) {
    double meas = 0, model = 0;
    for (std::size_t k = k0; k < k0 + 10; ++k) meas += p[k];
    const int fine = 200;
    for (int i = 0; i < fine; ++i) {
      const double ff = f[k0] - 0.5 * (f[1] - f[0]) + (i + 0.5) * 10 * (f[1] - f[0]) / fine;
      model += m.acceleration_psd(ff, x_m, v, t) * 10.0 / fine;
    }
    INFO("band " << f[k0] << "-" << f[k0 + 9] << " Hz: simulated " << meas << " model " << model << " tol " << tol);
    CHECK(std::fabs(meas / model - 1) <= tol);
    ++bands;
  }
  CHECK(bands >= 18);
}
}  // namespace

TEST_CASE("simulated PSD agrees with the analytic PSD within Welch's bounds, 0.5-20 Hz", "[sim][slow]") {
  const CarClass car = builtin_car_class("metro-zhou2009");
  SECTION("centre, 60 km/h, class 4, 80 passengers") { check_against_model(car, 80, 0.0, 60, 4); }
  SECTION("above a bogie, 45 km/h, class 5, empty") { check_against_model(car, 0, 8.75, 45, 5); }
}

TEST_CASE("simulator is deterministic and keeps the timeline", "[sim]") {
  const CarClass car = builtin_car_class("metro-zhou2009");
  const sim::Line line = sim::random_line(3, 3, car.rated_capacity());
  sim::SimOptions o;
  sim::LineSimulator a(car, line, o), b(car, line, o);
  ImuSample x, y;
  std::size_t n = 0;
  while (a.next(&x)) {
    REQUIRE(b.next(&y));
    REQUIRE(x.accel_g[2] == y.accel_g[2]);
    ++n;
  }
  CHECK_FALSE(b.next(&y));
  CHECK(n == a.samples_total());
  const auto& t = a.truth();
  REQUIRE(t.size() == 3);
  for (std::size_t i = 0; i < t.size(); ++i) {
    CHECK(t[i].start_s < t[i].cruise_start_s);
    CHECK(t[i].cruise_end_s < t[i].end_s);
    if (i > 0) CHECK(t[i].start_s == Approx(t[i - 1].end_s + line.dwell_s));
  }
  CHECK_THROWS_AS(sim::LineSimulator(builtin_car_class("two-dof-report"), line, o), std::invalid_argument);
}
