#include "common/vehicle/beam_modes.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace paxsense::vehicle {

double free_free_lambda(int i) {
  if (i < 1) throw std::invalid_argument("free_free_lambda: i >= 1");
  double x = (i + 0.5) * std::numbers::pi;
  for (int it = 0; it < 60; ++it) {
    const double f = std::cosh(x) * std::cos(x) - 1.0;
    const double df = std::sinh(x) * std::cos(x) - std::cosh(x) * std::sin(x);
    const double dx = f / df;
    x -= dx;
    if (std::fabs(dx) < 1e-14 * x) break;
  }
  return x;
}

BeamMode free_free_mode(int i, double length_m) {
  const double lam = free_free_lambda(i);
  BeamMode m;
  m.beta = lam / length_m;
  m.sigma = (std::cosh(lam) - std::cos(lam)) / (std::sinh(lam) - std::sin(lam));
  return m;
}

double BeamMode::shape(double xi) const {
  const double b = beta * xi;
  return std::cosh(b) + std::cos(b) - sigma * (std::sinh(b) + std::sin(b));
}

double BeamMode::slope(double xi) const {
  const double b = beta * xi;
  return beta * (std::sinh(b) - std::sin(b) - sigma * (std::cosh(b) + std::cos(b)));
}

}  // namespace paxsense::vehicle
