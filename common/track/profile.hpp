#pragma once
// A realised vertical track profile z(s) along one segment, deterministic by seed.
//
// Built once on a uniform grid (dx, default 0.05 m) by an inverse FFT of one random coefficient
// per wavenumber Ω_m = m·ΔΩ over wavelengths min_wavelength_m … 304.8 m, with mean power
// 2·S(Ω)·ΔΩ, so its expected variance is ∫S dΩ over that band; every trip over the same segment
// (same seed) sees the same track. Two kinds of realisation (Realisation):
//  - kGaussian (the default): complex normal coefficients, i.e. a sample of the Gaussian process
//    with spectrum S. Like measured track, its periodogram scatters about S (exponentially per
//    wavenumber), so a Welch average over one ride has the χ² spread the estimator's likelihood
//    assumes.
//  - kExactSpectrum: amplitude exactly √(2·S·ΔΩ), random phase (the form of the public MATLAB
//    generators, notes/domain.md). Its variance is ∫S dΩ to rounding, but a Welch average over
//    most of its period is nearly S itself, with far less scatter than real track: a benchmark
//    on it flatters long rides.
// The FRA spectrum is defined down to 1.524 m; the default 0.25 m extends its form to shorter
// wavelengths so that the carbody's first bending mode (8–13 Hz) is excited down to ~30 km/h,
// as it is on real track (at 60 km/h a 1.524 m wavelength is only 10.9 Hz). The grid is
// periodic with period ≥ length_m + margin_m; sampling beyond it wraps. Values in m.

#include <cstdint>
#include <vector>

#include "common/track/track_psd.hpp"

namespace paxsense::track {

enum class Realisation { kGaussian, kExactSpectrum };

class TrackProfile {
 public:
  TrackProfile(const TrackSpectrum& spectrum, double length_m, std::uint64_t seed, double dx_m = 0.05,
               double margin_m = 60.0, double min_wavelength_m = 0.25, Realisation kind = Realisation::kGaussian);

  // Height (m) at distance s (m), Catmull–Rom cubic interpolation of the grid.
  double height(double s_m) const;
  // Slope dz/ds at s (derivative of the same cubic).
  double slope(double s_m) const;
  double period_m() const { return dx_ * static_cast<double>(z_.size()); }
  double dx_m() const { return dx_; }
  const std::vector<double>& samples() const { return z_; }

 private:
  double dx_;
  std::vector<double> z_;
};

}  // namespace paxsense::track
