// PAXSENSE_ACCURACY_SPECTRA=gaussian: the estimator on data that differ from its model in nothing
// but their randomness.
#pragma once

#include <random>

#include "common/estimate/estimator.hpp"
#include "common/summary/summary.hpp"

namespace paxsense::bench {

// A cruise spectrum's band replaced by the Welch average of a stationary Gaussian process with
// exactly the model's spectrum, at the ride's true load n and speed v and the level fitted there:
// a series of the ride's (n_avg + 1)·nperseg/2 samples synthesised in the frequency domain
// (complex normal coefficients, real and imaginary parts each of variance P(f)·fs/4M, on a grid
// of M ≥ 4 × the series' length; P interpolated from the bank's fine grid, the noise floor beyond
// it) and averaged by the pipeline's own Welch (dsp::WelchAccumulator, 50 % overlap). Whole-ride
// spectra, which mix speeds, are returned as they are, and so is everything outside the band.
// Each ride should draw from a generator of its own (seeded from its simulator seed), so that a
// run with these spectra holds the same rides as one without: the two compare ride by ride.
PsdSummary gaussian_spectrum(const estimate::Estimator& truth, PsdSummary s, double n, double v, std::mt19937_64& rng);

}  // namespace paxsense::bench
