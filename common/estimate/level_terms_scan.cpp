// level_terms_f: the float likelihood kernel for scans (level_terms.hpp). Eight independent
// lanes, each with its own sums and its own running product of u renormalised by the float's
// binary exponent every bin; the lanes are combined once at the end, and the one logarithm is a
// polynomial. Built with fast-math flags (common/CMakeLists.txt): sums may be reordered and the
// division may become a reciprocal estimate refined by a Newton step; nothing here meets a NaN
// or an infinity (x ≥ 0 finite, a > 0, N0 > 0).
#include <cmath>
#include <cstring>

#include "common/estimate/level_terms.hpp"

namespace paxsense::estimate {
namespace {

// ln x for a positive normal float: x = m·2^e with m in [√½, √2), ln m by a degree-7
// polynomial in t = m − 1 (interpolated at Chebyshev nodes; |error| < 2.6e-7).
[[gnu::always_inline]] inline float fast_log(float x) {
  const auto bits = std::bit_cast<std::uint32_t>(x);
  float e = static_cast<float>(static_cast<int>(bits >> 23) - 127);
  float m = std::bit_cast<float>((bits & 0x007fffffu) | 0x3f800000u);
  if (m > 1.41421356f) m *= 0.5f, e += 1.0f;
  const float t = m - 1.0f;
  const float poly =
      3.5902293e-08f +
      t * (1.0000042f + t * (-0.50001428f + t * (0.33298300f + t * (-0.24902803f + t * (0.20690040f + t * (-0.18732522f + t * 0.11324219f))))));
  return poly + e * 0.69314718f;
}

// e^x for the level, |x| < 700, to float accuracy: x = k ln 2 + r with |r| ≤ ½ ln 2, e^r by
// its Taylor series to r⁸ in Estrin's form (relative error < 2e-10), 2^k from the exponent bits;
// inline, unlike the library's exp.
[[gnu::always_inline]] inline double exp_level(double x) {
  x = x < -700.0 ? -700.0 : (x > 700.0 ? 700.0 : x);
  const double kd = x * 1.4426950408889634;
  const auto k = static_cast<std::int64_t>(kd + (kd >= 0 ? 0.5 : -0.5));
  const double r = x - static_cast<double>(k) * 0.6931471805599453;
  const double r2 = r * r, r4 = r2 * r2;
  const double p01 = 1.0 + r, p23 = 0.5 + r * (1.0 / 6), p45 = 1.0 / 24 + r * (1.0 / 120), p67 = 1.0 / 720 + r * (1.0 / 5040);
  const double e = (p01 + r2 * p23) + r4 * ((p45 + r2 * p67) + r4 * (1.0 / 40320));
  return e * std::bit_cast<double>(static_cast<std::uint64_t>(k + 1023) << 52);
}

// Eight float lanes (GCC/Clang vector extensions: AVX registers in the x86-64-v3 clone, pairs of
// SSE or NEON registers otherwise).
typedef float v8f __attribute__((vector_size(32)));
typedef std::uint32_t v8u __attribute__((vector_size(32)));

// The per-bin work for one group of 8 lanes: sums of w, u, u·w and u²(2w − 1), and the running
// product of u with its binary exponents (raw, the bias taken off at the end).
struct Lanes {
  v8f sw{}, su{}, suw{}, sh{}, pr = v8f{} + 1.0f;
  v8u ex{};
};
[[gnu::always_inline]] inline void add_bins(Lanes& s, const float* x, const float* p, float a_s, float n0_s) {
  const v8f a = v8f{} + a_s, n0 = v8f{} + n0_s;
  v8f xb, pb;
  std::memcpy(&xb, x, sizeof xb);
  std::memcpy(&pb, p, sizeof pb);
  const v8f q = 1.0f / (a + n0 * xb);
  const v8f u = a * q, w = pb * xb * q;
  s.sw += w;
  s.su += u;
  s.suw += u * w;
  s.sh += u * u * (2.0f * w - 1.0f);
  // pr in [1, 2) times u in [1e-30, 1] stays a normal float.
  const v8f uc = u > 1e-30f ? u : v8f{} + 1e-30f;
  const v8u bits = reinterpret_cast<v8u>(s.pr * uc);
  s.ex += bits >> 23;
  s.pr = reinterpret_cast<v8f>((bits & 0x007fffffu) | 0x3f800000u);
}

}  // namespace

// Two groups of lanes take alternate blocks of 8 bins, so that each sum's chain of additions
// is half as long.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
LevelTerms level_terms_f(const float* x, const float* p, std::size_t nb, std::size_t ns, double log_a, double n0_d, double sum_ln_m) {
  const float a = static_cast<float>(exp_level(log_a)), n0 = static_cast<float>(n0_d);
  Lanes A, B;
  std::size_t c0 = 0;
  for (; c0 + 16 <= ns; c0 += 16) {
    add_bins(A, x + c0, p + c0, a, n0);
    add_bins(B, x + c0 + 8, p + c0 + 8, a, n0);
  }
  if (c0 < ns) add_bins(A, x + c0, p + c0, a, n0);
  const v8f sw = A.sw + B.sw, su = A.su + B.su, suw = A.suw + B.suw, sh = A.sh + B.sh, pr = A.pr * B.pr;
  const v8u ex = A.ex + B.ex;
  float w = 0, g = 0, h = 0, prod = 1;  // 8 factors in [1, 4): below 65 536
  std::int64_t e = -127 * static_cast<std::int64_t>(ns);  // the exponent bias, once per bin
  for (int l = 0; l < 8; ++l) {
    w += sw[l], g += su[l] - suw[l], h += sh[l];
    prod *= pr[l];
    e += ex[l];
  }
  h += g;  // g and the u²(2w − 1) of a padded bin (1 and −1) cancel in h
  const double lu = static_cast<double>(fast_log(prod)) + static_cast<double>(e) * std::numbers::ln2;
  return {static_cast<double>(nb) * log_a - lu + sum_ln_m + static_cast<double>(w), static_cast<double>(g) - static_cast<double>(ns - nb),
          static_cast<double>(h)};
}

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
double ride_row_f(const float* x, const float* ramp, std::size_t ns, double cruise_share, double ramp_share, float* out) {
  const v8f c = v8f{} + static_cast<float>(cruise_share), r = v8f{} + static_cast<float>(ramp_share);
  v8f pr = v8f{} + 1.0f;
  v8u ex{};
  for (std::size_t c0 = 0; c0 < ns; c0 += 8) {
    v8f xb, rb;
    std::memcpy(&xb, x + c0, sizeof xb);
    std::memcpy(&rb, ramp + c0, sizeof rb);
    const auto valid = xb > 0.0f;
    const v8f xs = valid ? xb : v8f{} + 1.0f;
    v8f m = c / xs + r * rb;
    m = m > 1e-30f ? m : v8f{} + 1e-30f;
    const v8f o = valid ? 1.0f / m : v8f{};
    std::memcpy(out + c0, &o, sizeof o);
    // pr in [1, 2) times m in [1e-30, 1e30] (any row the model gives) stays a normal float.
    const v8u bits = reinterpret_cast<v8u>(pr * (valid ? m : v8f{} + 1.0f));
    ex += bits >> 23;
    pr = reinterpret_cast<v8f>((bits & 0x007fffffu) | 0x3f800000u);
  }
  float prod = 1;  // 8 factors in [1, 2)
  std::int64_t e = -127 * static_cast<std::int64_t>(ns);
  for (int l = 0; l < 8; ++l) prod *= pr[l], e += ex[l];
  return static_cast<double>(fast_log(prod)) + static_cast<double>(e) * std::numbers::ln2;
}

}  // namespace paxsense::estimate
