#include "common/track/track_psd.hpp"

#include <numbers>
#include <stdexcept>
#include <string>

namespace paxsense::track {

double fra_av_m2_rad(int track_class) {
  static const double kAvCm2[] = {1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339};
  if (track_class < 1 || track_class > 6)
    throw std::invalid_argument("FRA track class must be 1-6, got " + std::to_string(track_class));
  return kAvCm2[track_class - 1] * 1e-4;
}

TrackSpectrum TrackSpectrum::fra(int track_class, bool low_cutoff) {
  TrackSpectrum t;
  t.av_m2_rad = fra_av_m2_rad(track_class);
  t.omega_r = low_cutoff ? kOmegaR : 0.0;
  return t;
}

double TrackSpectrum::spatial(double w) const {
  const double w2 = w * w;
  return k * av_m2_rad * omega_c * omega_c / ((w2 + omega_r * omega_r) * (w2 + omega_c * omega_c));
}

double TrackSpectrum::temporal_hz(double f_hz, double v) const {
  const double omega = 2.0 * std::numbers::pi * f_hz;
  return 2.0 * std::numbers::pi * spatial(omega / v) / v;
}

}  // namespace paxsense::track
