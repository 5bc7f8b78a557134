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

}  // namespace paxsense::dsp
