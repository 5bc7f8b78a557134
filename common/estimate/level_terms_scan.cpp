// level_terms_f, the float likelihood kernel for scans (level_terms.hpp), and ride_row_f: the
// per-bin work in float lanes (lanes.hpp), the one logarithm a polynomial. Built with fast-math flags (common/CMakeLists.txt): sums may be reordered and the
// division may become a reciprocal estimate refined by a Newton step; nothing here meets a NaN
// or an infinity (x ≥ 0 finite, a > 0, N0 > 0).
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>

#include "common/estimate/lanes.hpp"
#include "common/estimate/level_terms.hpp"

// Each public kernel in three builds on x86-64 with GCC, chosen when the program loads by what
// the processor has: x86-64-v4 (AVX-512: the 256-bit vectors of lanes.hpp, with 32 vector
// registers instead of 16, which the three-row kernels' accumulators need; 2-4 % faster estimates
// than the v3 build on this project's VM, estimator_bench), x86-64-v3 (AVX2, FMA) and the default.
// PAXSENSE_KERNEL_ONE_ISA builds one version only, for the ISA the TU is compiled for: the
// kernel tests run each level that way (tests/CMakeLists.txt), since the loader would give them
// the processor's best one only.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(PAXSENSE_KERNEL_ONE_ISA)
#define PAXSENSE_KERNEL_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define PAXSENSE_KERNEL_CLONES
#endif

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

// ln of the sums' running product, prod · 2^exp2.
[[gnu::always_inline]] inline double log_product(const LevelSums<float>& s) {
  return static_cast<double>(fast_log(s.prod)) + static_cast<double>(s.exp2) * std::numbers::ln2;
}

// The terms from a row's sums (product Π u) ...
[[gnu::always_inline]] inline LevelTerms terms(const LevelSums<float>& s, std::size_t nb, std::size_t ns, double log_a, double sum_ln_m) {
  return {static_cast<double>(nb) * log_a - log_product(s) + sum_ln_m + s.w, s.g - static_cast<double>(ns - nb), s.h};
}

// ... and from a whole ride's sums (product Π D, Σ ln E = Σ ln D + Σ ln m_c).
[[gnu::always_inline]] inline LevelTerms ride_terms(const LevelSums<float>& s, std::size_t nb, std::size_t ns, double sum_ln_m) {
  return {log_product(s) + sum_ln_m + s.w, s.g - static_cast<double>(ns - nb), s.h};
}

// The three rows' levels a = e^(ln a), in float.
[[gnu::always_inline]] inline void levels3(const double* log_a, float* a) {
  for (int r = 0; r < 3; ++r) a[r] = static_cast<float>(exp_level(log_a[r]));
}

}  // namespace

PAXSENSE_KERNEL_CLONES
LevelTerms level_terms_f(const float* x, const float* p, std::size_t nb, std::size_t ns, double log_a, double n0, double sum_ln_m) {
  return terms(level_sums<float>(x, p, ns, static_cast<float>(exp_level(log_a)), static_cast<float>(n0)), nb, ns, log_a, sum_ln_m);
}

PAXSENSE_KERNEL_CLONES
LevelTerms level_terms_f(PackedRow x, const float* p, std::size_t nb, std::size_t ns, double log_a, double n0, double sum_ln_m) {
  return terms(level_sums<float>(x, p, ns, static_cast<float>(exp_level(log_a)), static_cast<float>(n0)), nb, ns, log_a, sum_ln_m);
}

PAXSENSE_KERNEL_CLONES
void level_terms_f3(const float* const* x, const float* p, std::size_t nb, std::size_t ns, const double* log_a, double n0, const double* sum_ln_m,
                    LevelTerms* out) {
  float a[3];
  levels3(log_a, a);
  LevelSums<float> s[3];
  level_sums_rows<float, 3>(x, p, ns, a, static_cast<float>(n0), s);
  for (int r = 0; r < 3; ++r) out[r] = terms(s[r], nb, ns, log_a[r], sum_ln_m[r]);
}

PAXSENSE_KERNEL_CLONES
LevelTerms level_terms_ride_f(const float* x, const float* ramp, double cruise_share, double ramp_share, const float* p, std::size_t nb, std::size_t ns,
                              double log_a, double n0, double sum_ln_m) {
  const auto s = level_sums_ride<float>(x, ramp, p, nb, ns, static_cast<float>(cruise_share), static_cast<float>(ramp_share),
                                        static_cast<float>(exp_level(log_a)), static_cast<float>(n0));
  return ride_terms(s, nb, ns, sum_ln_m);
}

PAXSENSE_KERNEL_CLONES
LevelTerms level_terms_ride_f(PackedRow x, PackedRow ramp, double cruise_share, double ramp_share, const float* p, std::size_t nb, std::size_t ns,
                              double log_a, double n0, double sum_ln_m) {
  const auto s = level_sums_ride<float>(x, ramp, p, nb, ns, static_cast<float>(cruise_share), static_cast<float>(ramp_share),
                                        static_cast<float>(exp_level(log_a)), static_cast<float>(n0));
  return ride_terms(s, nb, ns, sum_ln_m);
}

PAXSENSE_KERNEL_CLONES
void level_terms_ride_f3(const float* const* x, const float* const* ramp, double cruise_share, double ramp_share, const float* p, std::size_t nb,
                         std::size_t ns, const double* log_a, double n0, const double* sum_ln_m, LevelTerms* out) {
  float a[3];
  levels3(log_a, a);
  LevelSums<float> s[3];
  level_sums_ride_rows<float, 3>(x, ramp, p, nb, ns, static_cast<float>(cruise_share), static_cast<float>(ramp_share), a, static_cast<float>(n0), s);
  for (int r = 0; r < 3; ++r) out[r] = ride_terms(s[r], nb, ns, sum_ln_m[r]);
}

namespace {
// ride_row_f on float or packed rows (SumLog false: ride_row_values_f, returning 0).
template <bool SumLog, class Row>
[[gnu::always_inline]] inline double ride_row(const Row& x, const Row& ramp, std::size_t ns, double cruise_share, double ramp_share, float* out) {
  using V = Lanes<float>::V;
  const V c = V{} + static_cast<float>(cruise_share), r = V{} + static_cast<float>(ramp_share);
  Lanes<float> lm;  // Σ ln m by its running product
  for (std::size_t c0 = 0; c0 < ns; c0 += 8) {
    V xb, rb;
    Lanes<float>::load(x, c0, &xb);
    Lanes<float>::load(ramp, c0, &rb);
    const auto valid = xb > 0.0f;
    const V xs = valid ? xb : V{} + 1.0f;
    V m = c / xs + r * rb;
    m = m > 1e-30f ? m : V{} + 1e-30f;
    const V o = valid ? 1.0f / m : V{};
    std::memcpy(out + c0, &o, sizeof o);
    if constexpr (SumLog) lm.mul(valid ? m : V{} + 1.0f);  // m ≤ 1e30 for any row the model gives
  }
  if constexpr (!SumLog) return 0;
  float prod = 1;  // 8 factors in [1, 2)
  std::int64_t e = -127 * static_cast<std::int64_t>(ns);
  for (int l = 0; l < 8; ++l) prod *= lm.pr[l], e += lm.ex[l];
  return static_cast<double>(fast_log(prod)) + static_cast<double>(e) * std::numbers::ln2;
}
}  // namespace

PAXSENSE_KERNEL_CLONES
double ride_row_f(const float* x, const float* ramp, std::size_t ns, double cruise_share, double ramp_share, float* out) {
  return ride_row<true>(x, ramp, ns, cruise_share, ramp_share, out);
}

PAXSENSE_KERNEL_CLONES
double ride_row_f(PackedRow x, PackedRow ramp, std::size_t ns, double cruise_share, double ramp_share, float* out) {
  return ride_row<true>(x, ramp, ns, cruise_share, ramp_share, out);
}

PAXSENSE_KERNEL_CLONES
void ride_row_values_f(const float* x, const float* ramp, std::size_t ns, double cruise_share, double ramp_share, float* out) {
  ride_row<false>(x, ramp, ns, cruise_share, ramp_share, out);
}

PAXSENSE_KERNEL_CLONES
void ride_row_values_f(PackedRow x, PackedRow ramp, std::size_t ns, double cruise_share, double ramp_share, float* out) {
  ride_row<false>(x, ramp, ns, cruise_share, ramp_share, out);
}

}  // namespace paxsense::estimate
