#include "common/vehicle/two_dof.hpp"

#include <catch2/catch.hpp>
#include <complex>
#include <numbers>

using namespace paxsense;

TEST_CASE("2-DOF transfer function matches the state-space model of the equations of motion", "[two_dof]") {
  const CarClass c = builtin_car_class("two-dof-report");
  for (double n : {0.0, 100.0, 250.0}) {
    vehicle::TwoDofModel m(c, n);
    const Eigen::Matrix4d A = m.A();
    const Eigen::Matrix<double, 4, 2> B = m.B();
    for (double f : {0.05, 0.5, 0.9, 1.3, 3.0, 7.5, 20.0}) {
      const std::complex<double> s(0, 2 * std::numbers::pi * f);
      // Track input z0 with ż0 = s z0: u = [1, s].
      Eigen::Matrix4cd M = s * Eigen::Matrix4cd::Identity() - A.cast<std::complex<double>>();
      Eigen::Vector2cd u(1.0, s);
      Eigen::Vector4cd x = M.partialPivLu().solve(B.cast<std::complex<double>>() * u);
      const std::complex<double> h = m.transfer(f);
      INFO("n=" << n << " f=" << f);
      CHECK(std::abs(h - x(0)) <= 1e-9 * std::abs(x(0)));
    }
    CHECK(std::abs(m.transfer(1e-4)) == Approx(1.0).epsilon(1e-4));  // follows the track slowly
  }
}

TEST_CASE("2-DOF resonance falls as passengers board", "[two_dof]") {
  const CarClass c = builtin_car_class("two-dof-report");
  auto peak = [&](double n) {
    vehicle::TwoDofModel m(c, n);
    double best = 0, fb = 0;
    for (double f = 0.2; f < 3; f += 0.001)
      if (std::abs(m.transfer(f)) > best) best = std::abs(m.transfer(f)), fb = f;
    return fb;
  };
  CHECK(peak(0) > peak(100));
  CHECK(peak(100) > peak(250));
}
