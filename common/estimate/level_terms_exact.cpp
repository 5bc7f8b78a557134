// level_terms_d: the double likelihood kernel (level_terms.hpp), vectorised over bins in blocks
// of 8 whose products of u go into one LogProduct.
#include <algorithm>

#include "common/estimate/level_terms.hpp"

namespace paxsense::estimate {

LevelTerms level_terms_d(const float* x, const double* p, std::size_t nb, double a, double n0, double sum_ln_m) {
  double sw = 0, g = 0, h = 0;
  LogProduct lu;
  for (std::size_t c0 = 0; c0 < nb; c0 += 8) {
    const std::size_t c1 = std::min(nb, c0 + 8);
    double csw = 0, cg = 0, ch = 0, prod = 1;
#pragma omp simd reduction(+ : csw, cg, ch) reduction(* : prod)
    for (std::size_t b = c0; b < c1; ++b) {
      const double xb = x[b];
      const double q = 1.0 / (a + n0 * xb);
      const double u = a * q, w = p[b] * xb * q, sres = 1.0 - w;
      csw += w;
      cg += u * sres;
      ch += u * sres + u * u * (1.0 - 2.0 * sres);
      prod *= u;
    }
    sw += csw, g += cg, h += ch;
    lu.mul(prod);  // a product of 8 u stays far inside the double range for any u the model gives
  }
  return {static_cast<double>(nb) * std::log(a) - lu.log() + sum_ln_m + sw, g, h};
}

}  // namespace paxsense::estimate
