#pragma once
// The estimator's inner loops: −ℓ of one spectrum at track level a against one model row, with
// its first two derivatives in ln a, from x_k = 1/m_k:
//   nll = Σ_k [ln E_k + P_k/E_k],  E_k = a/x_k + N0
// written around one division per bin (q = 1/(a + N0 x), u = a q = a m/E, w = P x q = P/E):
//   nll = B ln a − Σ ln u + Σ ln m + Σ w,   g = Σ u (1 − w),   h = Σ [u (1 − w) + u² (2w − 1)]
// (B bins; the caller multiplies by the Welch average count K and adds its priors). Σ ln u is
// taken as the logarithm of a running product brought back to [1, 2) by its binary exponent
// (one logarithm per call, not one per bin).
//
// Two variants: level_terms_d in double, for the likelihood compared between candidates and
// profiled for the interval; level_terms_f in float, for the scans (about 400 calls per
// estimate), built with fast-math flags in its own translation unit and, on x86-64 with GCC, as
// an AVX2 clone beside the default one.

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>

namespace paxsense::estimate {

struct LevelTerms {
  double nll, g, h;
};

// Σ ln of many positive factors as the logarithm of their running product, brought back to
// [0.5, 1) by its binary exponent after each multiplication: one logarithm in all. Each factor
// multiplied in must stay inside the double range (callers multiply in products of 8 bins).
class LogProduct {
 public:
  void mul(double factor) {
    const double p = std::max(mant_ * factor, std::numeric_limits<double>::min());
    const auto bits = std::bit_cast<std::uint64_t>(p);
    exp2_ += static_cast<long>((bits >> 52) & 0x7ff) - 1022;
    mant_ = std::bit_cast<double>((bits & ~(std::uint64_t{0x7ff} << 52)) | (std::uint64_t{1022} << 52));
  }
  double log() const { return std::log(mant_) + static_cast<double>(exp2_) * std::numbers::ln2; }

 private:
  double mant_ = 1;
  long exp2_ = 0;
};

// Both take nb bins padded with zeros to ns ≥ nb entries, ns a multiple of 8 (a padded bin gives
// u = 1, w = 0: it adds nothing but 1 to g, which is taken off again), the level as ln a, and
// sum_ln_m = Σ ln m_k of the row.
LevelTerms level_terms_d(const float* x, const double* p, std::size_t nb, std::size_t ns, double log_a, double n0, double sum_ln_m);

// Float accuracy (a relative 1e-6 per term): for locating minima, not for the reported −ℓ.
LevelTerms level_terms_f(const float* x, const float* p, std::size_t nb, std::size_t ns, double log_a, double n0, double sum_ln_m);

// Three rows x[0..2] against the same spectrum, row r at level log_a[r] with sum_ln_m[r], into
// out[0..2]: level_terms_f of each (to float rounding: the bins are summed in another order),
// in less time than three calls, because the three rows' work interleaves.
void level_terms_f3(const float* const* x, const float* p, std::size_t nb, std::size_t ns, const double* log_a, double n0, const double* sum_ln_m,
                    LevelTerms* out);

// level_terms_f of a whole ride's model row (ride_row_f below) without making the row: the
// row's m_k = c/x_k + r·ramp_k computed bin by bin inside the kernel (x the cruise row, padded
// with zeros to ns; ramp the ramp-averaged row; sum_ln_m = Σ ln m of the cruise row x, as the
// table gives it), one division per bin as in level_terms_f. Float, like level_terms_f.
LevelTerms level_terms_ride_f(const float* x, const float* ramp, double cruise_share, double ramp_share, const float* p, std::size_t nb, std::size_t ns,
                              double log_a, double n0, double sum_ln_m);
// Three such rows of one ride profile at once (as level_terms_f3 is to level_terms_f).
void level_terms_ride_f3(const float* const* x, const float* const* ramp, double cruise_share, double ramp_share, const float* p, std::size_t nb,
                         std::size_t ns, const double* log_a, double n0, const double* sum_ln_m, LevelTerms* out);

// A whole ride's model row (WelchModel::over_ride on a table's grid): m_k = c/x_k + r·ramp_k
// (c, r: the cruise and ramp time shares), written as out_k = 1/m_k over ns entries (0 where
// x_k = 0, the padding); returns Σ ln m_k over the bins with x_k > 0. m_k is kept ≥ 1e-30.
// Float, with Σ ln m to about 1e-5 absolute.
double ride_row_f(const float* x, const float* ramp, std::size_t ns, double cruise_share, double ramp_share, float* out);

}  // namespace paxsense::estimate
