#include "common/estimate/whittle_inflation.hpp"

#include <cmath>
#include <stdexcept>

namespace paxsense::estimate {

double whittle_variance_inflation(const std::vector<double>& g, const std::vector<std::vector<double>>& nuisance,
                                  const std::vector<double>& c) {
  const std::size_t nb = g.size();
  auto dot = [&](const std::vector<double>& a, const std::vector<double>& b) {
    double s = 0;
    for (std::size_t k = 0; k < nb; ++k) s += a[k] * b[k];
    return s;
  };
  // Gram–Schmidt: an orthonormal basis of the nuisances' span, then g less its projection on it.
  std::vector<std::vector<double>> basis;
  for (const auto& u : nuisance) {
    if (u.size() != nb) throw std::invalid_argument("whittle_variance_inflation: gradient sizes differ");
    std::vector<double> v = u;
    for (const auto& b : basis) {
      const double p = dot(v, b);
      for (std::size_t k = 0; k < nb; ++k) v[k] -= p * b[k];
    }
    const double norm = std::sqrt(dot(v, v)), scale = std::sqrt(dot(u, u));
    if (!(norm > 1e-9 * scale)) continue;
    for (double& x : v) x /= norm;
    basis.push_back(std::move(v));
  }
  std::vector<double> r = g;
  for (const auto& b : basis) {
    const double p = dot(r, b);
    for (std::size_t k = 0; k < nb; ++k) r[k] -= p * b[k];
  }
  const double rr = dot(r, r);
  if (!(rr > 1e-12 * dot(g, g)) || c.empty()) return 1.0;
  double q = 0;
  for (std::size_t k = 0; k < nb; ++k) {
    q += c[0] * r[k] * r[k];
    for (std::size_t d = 1; d < c.size() && k + d < nb; ++d) q += 2.0 * c[d] * r[k] * r[k + d];
  }
  return q / rr;
}

}  // namespace paxsense::estimate
