#pragma once
// How the bins of a Welch PSD estimate are correlated (the estimator's likelihood treats them as
// independent; its intervals need to know by how much that overstates the information).
//
// For a spectrum locally white over the window's bandwidth, the DFT coefficients of one segment at
// bins k and k + d are correlated by ρ(d, 0) = Σ_n w[n]² e^{−2πi d n/N} / Σ_n w[n]², and those of
// two segments `lag` steps apart by ρ(d, lag) = Σ_n w[n] w[n − lag·step] e^{−2πi d n/N} / Σ w²;
// periodogram values (|X|², complex Gaussian) then have correlation |ρ|². A Welch average over
// n_avg segments has
//   n_avg · Cov(P_k, P_{k+d}) / (E_k E_{k+d}) = c[|d|] = Σ_lag (1 − |lag|/n_avg) |ρ(d, lag)|²
// (lag from −(n_avg − 1) to n_avg − 1), so c[0] = 1 for segments that do not overlap. For the
// pipeline's periodic Hann window with 50 % overlap: |ρ(1, 0)|² = 4/9, |ρ(2, 0)|² = 1/36 and
// |ρ(0, 1)|² = 1/36, i.e. for many segments c = {1.056, 0.484, 0.042, 0.002}: the overlap adds
// little, the window's leakage into the neighbouring bins most.
// Bins near DC and Nyquist (where X and its conjugate correlate too) are not covered.

#include <complex>
#include <cstddef>
#include <vector>

namespace paxsense::dsp {

// c[0..max_lag] as above for window w (length nperseg), segment step `step`, n_avg ≥ 1 segments.
// Throws std::invalid_argument for an empty window, step 0 or n_avg 0.
std::vector<double> welch_bin_covariance(const std::vector<double>& w, std::size_t step, std::size_t n_avg,
                                         std::size_t max_lag = 3);

// The same for the pipeline's Welch (periodic Hann, nperseg/2 overlap), cached per nperseg
// (thread-safe; the cache holds the per-lag |ρ|², not the n_avg sums).
std::vector<double> hann_welch_bin_covariance(std::size_t nperseg, std::size_t n_avg, std::size_t max_lag = 3);

// The periodic Hann window's transform W(x) = Σ_t w[t] e^{−2πi x t/N} (N = nperseg) at x bins:
// D(x)/2 − D(x − 1)/4 − D(x + 1)/4 with D the Dirichlet kernel; |x| < N.
std::complex<double> hann_transform(double x, std::size_t nperseg);

// The same without the locally white assumption, for the pipeline's Welch (periodic Hann,
// nperseg/2 overlap, fs_hz) of a Gaussian process whose PSD is `psd` at the frequencies `fine_hz`
// (a uniform grid, a few points per bin, reaching some bins beyond the bins asked for). The DFT
// coefficients of segments `lag` steps apart then have
//   C_lag(k, l) = Σ_j P_j W(k − f_j/Δf) W*(l − f_j/Δf) e^{−2πi f_j·lag·step/fs}
// (W the window's transform in bins), the Welch values E_k = C_0(k, k) up to a common scale, and
//   n_avg · Cov(P_k, P_l) / (E_k E_l) = Σ_lag (1 − |lag|/n_avg) |C_lag(k, l)|² / (E_k E_l).
// Where the spectrum varies within the window's bandwidth (a wheel-delay comb as fine as a few
// bins) neighbouring bins correlate otherwise than the 4/9 of a smooth one. Pairs further apart
// than max_offset bins are left 0.
struct WelchCovariance {
  std::size_t bins = 0;
  std::vector<double> expected;  // E_k, k = 0 … bins − 1 (bin_lo + k), in the units of psd × a common scale
  std::vector<double> matrix;    // bins × bins, row-major: n_avg · Cov(P_k, P_l) / (E_k E_l)
  double at(std::size_t k, std::size_t l) const { return matrix[k * bins + l]; }
};
// Throws std::invalid_argument for sizes that differ, fewer than two grid points, nperseg < 2,
// n_avg 0 or no bins.
WelchCovariance hann_welch_covariance_of(const std::vector<double>& fine_hz, const std::vector<double>& psd, double fs_hz,
                                         std::size_t nperseg, std::size_t bin_lo, std::size_t bins, std::size_t n_avg,
                                         std::size_t max_offset = 16);

}  // namespace paxsense::dsp
