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
// In float for the whole search (counted on estimator_bench's cruise spectra: 76 three-row calls
// in the coarse scans, about 160 calls in the fine scans and 35 in the exact phase — the
// candidates' comparison and the profile for the interval — per estimate), built with fast-math
// flags in its own translation unit and, on x86-64 with GCC, as AVX-512 and AVX2 clones beside
// the default one. The speed table's fine rows come packed in 16 bits (packed_row.hpp) and are
// decoded as the kernel reads them (three vector operations a block of eight bins); the coarse
// rows and the rows a search makes itself are float.

#include <cstddef>

#include "common/estimate/packed_row.hpp"

namespace paxsense::estimate {

struct LevelTerms {
  double nll, g, h;
};

// nb bins padded with zeros to ns ≥ nb entries, ns a multiple of 8 (a padded bin gives u = 1,
// w = 0: it adds nothing but 1 to g, which is taken off again), the level as ln a, and
// sum_ln_m = Σ ln m_k of the row. Float accuracy: about 1e-6 of the terms' magnitudes summed
// over the bins (tests/common/estimate/level_terms_test.cpp), K times that in the caller's −ℓ.
LevelTerms level_terms_f(const float* x, const float* p, std::size_t nb, std::size_t ns, double log_a, double n0, double sum_ln_m);
// The same on a packed row (the speed table's fine rows, packed_row.hpp), decoded in the kernel:
// level_terms_f of the decoded row.
LevelTerms level_terms_f(PackedRow x, const float* p, std::size_t nb, std::size_t ns, double log_a, double n0, double sum_ln_m);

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
// The same on packed rows (the table's fine cruise and ramp rows).
LevelTerms level_terms_ride_f(PackedRow x, PackedRow ramp, double cruise_share, double ramp_share, const float* p, std::size_t nb, std::size_t ns,
                              double log_a, double n0, double sum_ln_m);
// Three such rows of one ride profile at once (as level_terms_f3 is to level_terms_f).
void level_terms_ride_f3(const float* const* x, const float* const* ramp, double cruise_share, double ramp_share, const float* p, std::size_t nb,
                         std::size_t ns, const double* log_a, double n0, const double* sum_ln_m, LevelTerms* out);

// A whole ride's model row (WelchModel::over_ride on a table's grid): m_k = c/x_k + r·ramp_k
// (c, r: the cruise and ramp time shares), written as out_k = 1/m_k over ns entries (0 where
// x_k = 0, the padding); returns Σ ln m_k over the bins with x_k > 0. m_k is kept ≥ 1e-30.
// Float, with Σ ln m to about 1e-5 absolute. The search itself makes rows with
// ride_row_values_f (below) and mixes them inside level_terms_ride_f; this one, with its Σ ln m,
// is the row those kernels are tested against (level_terms_test.cpp).
double ride_row_f(const float* x, const float* ramp, std::size_t ns, double cruise_share, double ramp_share, float* out);
double ride_row_f(PackedRow x, PackedRow ramp, std::size_t ns, double cruise_share, double ramp_share, float* out);
// The same row without Σ ln m_k (for a scan's first level and the variance inflation, which
// need the row only).
void ride_row_values_f(const float* x, const float* ramp, std::size_t ns, double cruise_share, double ramp_share, float* out);
void ride_row_values_f(PackedRow x, PackedRow ramp, std::size_t ns, double cruise_share, double ramp_share, float* out);

}  // namespace paxsense::estimate
