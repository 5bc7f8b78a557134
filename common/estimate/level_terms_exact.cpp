// level_terms_d: the double likelihood kernel (level_terms.hpp). Two groups of four double lanes
// (vector extensions) take alternate blocks of 4 bins, each lane with its own sums and running
// product of u renormalised by the binary exponent; one exponential and one logarithm per call.
#include <cmath>
#include <cstring>

#include "common/estimate/level_terms.hpp"

namespace paxsense::estimate {
namespace {

typedef double v4d __attribute__((vector_size(32)));
typedef float v4f __attribute__((vector_size(16)));
typedef std::uint64_t v4u __attribute__((vector_size(32)));

struct Lanes {
  v4d sw{}, su{}, suw{}, sh{}, pr = v4d{} + 1.0;
  v4u ex{};
};

[[gnu::always_inline]] inline void add_bins(Lanes& s, const float* x, const double* p, double a_s, double n0_s) {
  const v4d a = v4d{} + a_s, n0 = v4d{} + n0_s;
  v4f xf;
  v4d pb;
  std::memcpy(&xf, x, sizeof xf);
  std::memcpy(&pb, p, sizeof pb);
  const v4d xb = __builtin_convertvector(xf, v4d);
  const v4d q = 1.0 / (a + n0 * xb);
  const v4d u = a * q, w = pb * xb * q;
  s.sw += w;
  s.su += u;
  s.suw += u * w;
  s.sh += u * u * (2.0 * w - 1.0);
  // pr in [1, 2) times u in [1e-300, 1] stays a normal double.
  const v4d uc = u > 1e-300 ? u : v4d{} + 1e-300;
  const v4u bits = reinterpret_cast<v4u>(s.pr * uc);
  s.ex += bits >> 52;
  s.pr = reinterpret_cast<v4d>((bits & 0x000fffffffffffffull) | 0x3ff0000000000000ull);
}

}  // namespace

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
LevelTerms level_terms_d(const float* x, const double* p, std::size_t nb, std::size_t ns, double log_a, double n0, double sum_ln_m) {
  const double a = std::exp(log_a);
  Lanes A, B;
  std::size_t c0 = 0;
  for (; c0 + 8 <= ns; c0 += 8) {
    add_bins(A, x + c0, p + c0, a, n0);
    add_bins(B, x + c0 + 4, p + c0 + 4, a, n0);
  }
  if (c0 < ns) add_bins(A, x + c0, p + c0, a, n0);
  double w = 0, g = 0, h = 0;
  LogProduct lu;
  std::int64_t e = -1023 * static_cast<std::int64_t>(ns);  // the exponent bias, once per bin
  for (int l = 0; l < 4; ++l) {
    w += A.sw[l] + B.sw[l], g += (A.su[l] - A.suw[l]) + (B.su[l] - B.suw[l]), h += A.sh[l] + B.sh[l];
    lu.mul(A.pr[l] * B.pr[l]);  // factors in [1, 4)
    e += static_cast<std::int64_t>(A.ex[l] + B.ex[l]);
  }
  h += g;  // g and the u²(2w − 1) of a padded bin (1 and −1) cancel in h
  const double sum_ln_u = lu.log() + static_cast<double>(e) * std::numbers::ln2;
  return {static_cast<double>(nb) * log_a - sum_ln_u + sum_ln_m + w, g - static_cast<double>(ns - nb), h};
}

}  // namespace paxsense::estimate
