#pragma once
// A realised vertical track profile z(s) along one segment, deterministic by seed.
//
// Built once on a uniform grid (dx, default 0.05 m) by an inverse FFT of random-phase
// amplitudes √(2·S(Ω)·ΔΩ) over wavelengths min_wavelength_m … 304.8 m, so its variance equals
// ∫S dΩ over that band and every trip over the same segment (same seed) sees the same track.
// The FRA spectrum is defined down to 1.524 m; the default 0.25 m extends its form to shorter
// wavelengths so that the carbody's first bending mode (8–13 Hz) is excited down to ~30 km/h,
// as it is on real track (at 60 km/h a 1.524 m wavelength is only 10.9 Hz). The grid is
// periodic with period ≥ length_m + margin_m; sampling beyond it wraps. Values in m.

#include <cstdint>
#include <vector>

#include "common/track/track_psd.hpp"

namespace paxsense::track {

class TrackProfile {
 public:
  TrackProfile(const TrackSpectrum& spectrum, double length_m, std::uint64_t seed, double dx_m = 0.05,
               double margin_m = 60.0, double min_wavelength_m = 0.25);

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
