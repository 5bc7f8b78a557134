#include "common/estimate/whittle_inflation.hpp"

#include <cmath>
#include <stdexcept>

namespace paxsense::estimate {

double whittle_variance_inflation(const double* g, const double* const* nuisance, std::size_t m, std::size_t nb, const double* c,
                                  std::size_t nc, double* work, double* residual) {
  // (The sums in any order: the compiler may vectorise them, common/CMakeLists.txt.)
  auto dot = [](const double* a, const double* b, std::size_t n) {
    double s = 0;
#pragma omp simd reduction(+ : s)
    for (std::size_t k = 0; k < n; ++k) s += a[k] * b[k];
    return s;
  };
  // Gram–Schmidt: an orthonormal basis of the nuisances' span (in work), then g less its
  // projection on it (in the last nb of work).
  std::size_t nbasis = 0;
  for (std::size_t u = 0; u < m; ++u) {
    double* v = work + nbasis * nb;
    for (std::size_t k = 0; k < nb; ++k) v[k] = nuisance[u][k];
    for (std::size_t b = 0; b < nbasis; ++b) {
      const double* e = work + b * nb;
      const double p = dot(v, e, nb);
      for (std::size_t k = 0; k < nb; ++k) v[k] -= p * e[k];
    }
    const double norm = std::sqrt(dot(v, v, nb)), scale = std::sqrt(dot(nuisance[u], nuisance[u], nb));
    if (!(norm > 1e-9 * scale)) continue;
    for (std::size_t k = 0; k < nb; ++k) v[k] /= norm;
    ++nbasis;
  }
  double* r = work + m * nb;
  for (std::size_t k = 0; k < nb; ++k) r[k] = g[k];
  for (std::size_t b = 0; b < nbasis; ++b) {
    const double* e = work + b * nb;
    const double p = dot(r, e, nb);
    for (std::size_t k = 0; k < nb; ++k) r[k] -= p * e[k];
  }
  const double rr = dot(r, r, nb);
  if (residual) *residual = rr;
  if (!(rr > 1e-12 * dot(g, g, nb)) || nc == 0) return 1.0;
  // rᵀ C r with C the bins' correlation, C(k, k + d) = c[d]: c[0] r·r plus twice each lag's sum.
  double q = c[0] * rr;
  for (std::size_t d = 1; d < nc && d < nb; ++d) q += 2.0 * c[d] * dot(r, r + d, nb - d);
  return q / rr;
}

double whittle_variance_inflation(const std::vector<double>& g, const std::vector<std::vector<double>>& nuisance,
                                  const std::vector<double>& c) {
  std::vector<const double*> u;
  for (const auto& x : nuisance) {
    if (x.size() != g.size()) throw std::invalid_argument("whittle_variance_inflation: gradient sizes differ");
    u.push_back(x.data());
  }
  std::vector<double> work((nuisance.size() + 1) * g.size());
  return whittle_variance_inflation(g.data(), u.data(), u.size(), g.size(), c.data(), c.size(), work.data());
}

}  // namespace paxsense::estimate
