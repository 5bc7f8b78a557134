#include "common/track/profile.hpp"

#include <fftw3.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <mutex>
#include <stdexcept>

#include "common/dsp/fftw_planner.hpp"

namespace paxsense::track {
namespace {
// Smallest even 2^a·3^b·5^c ≥ n: FFTW is fast on such sizes, and they waste far less than
// the next power of two.
std::size_t next_fft_size(std::size_t n) {
  std::size_t best = 1;
  while (best < n) best <<= 1;
  for (std::size_t p5 = 1; p5 < best; p5 *= 5)
    for (std::size_t p35 = p5; p35 < best; p35 *= 3)
      for (std::size_t m = p35 * 2; m < best; m <<= 1)
        if (m >= n) best = m;
  return best;
}
}  // namespace

TrackProfile::TrackProfile(const TrackSpectrum& spectrum, double length_m, std::uint64_t seed, double dx_m,
                           double margin_m, double min_wavelength_m, Realisation kind)
    : dx_(dx_m) {
  if (!(min_wavelength_m >= 4 * dx_m)) throw std::invalid_argument("track profile: min wavelength must be >= 4 dx");
  if (!(length_m > 0) || !(dx_m > 0)) throw std::invalid_argument("track profile: length and dx must be > 0");
  const double need = std::max(length_m + margin_m, 2.0 * kMaxWavelengthM);
  const std::size_t n = next_fft_size(static_cast<std::size_t>(std::ceil(need / dx_m)));
  const double period = dx_m * static_cast<double>(n);
  const double d_omega = 2.0 * std::numbers::pi / period;
  const double w_lo = 2.0 * std::numbers::pi / kMaxWavelengthM, w_hi = 2.0 * std::numbers::pi / min_wavelength_m;

  // Half-complex spectrum X[m], z[i] = Σ_m a_m cos(Ω_m x_i + φ_m) = Re Σ_m a_m e^{iφ} e^{iΩ x},
  // with a_m = √(2·S·ΔΩ) (kExactSpectrum) or a_m·|g|, g complex normal with E|g|² = 1 (kGaussian).
  // Scratch spectrum, reused by the thread: fresh megabyte buffers cost more in page faults
  // than the transform itself.
  thread_local std::vector<std::complex<double>> spec;
  spec.assign(n / 2 + 1, 0.0);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * std::numbers::pi);
  std::normal_distribution<double> normal(0.0, std::numbers::sqrt2 / 2);  // real and imaginary parts
  for (std::size_t m = 1; m < n / 2; ++m) {
    const double w = d_omega * static_cast<double>(m);
    // Drawn for every bin so the band edges do not shift the draws.
    std::complex<double> g;
    if (kind == Realisation::kGaussian) {
      const double re = normal(rng);
      g = {re, normal(rng)};
    } else {
      g = std::polar(1.0, phase(rng));
    }
    // The share of this bin's interval [w − ΔΩ/2, w + ΔΩ/2] inside the band, so the sum matches
    // ∫S dΩ over exactly the band whatever the grid.
    const double inside = std::min(w + 0.5 * d_omega, w_hi) - std::max(w - 0.5 * d_omega, w_lo);
    if (inside <= 0) continue;
    const double a = std::sqrt(2.0 * spectrum.spatial(w) * inside);
    // c2r computes z[i] = Σ_k X[k] e^{+2πi k i/n} with the Hermitian half doubled implicitly,
    // so put a/2·e^{iφ} to get a·cos(Ω x + φ).
    spec[m] = 0.5 * a * g;
  }
  z_.resize(n);
  std::lock_guard lock(dsp::fftw_planner_mutex());
  fftw_plan p = fftw_plan_dft_c2r_1d(static_cast<int>(n), reinterpret_cast<fftw_complex*>(spec.data()), z_.data(), FFTW_ESTIMATE);
  fftw_execute(p);
  fftw_destroy_plan(p);
}

namespace {
// Grid coordinate of s wrapped into [0, n): floor instead of fmod (this runs per wheel per step).
inline double wrap(double u, double n) { return u - n * std::floor(u / n); }
}  // namespace

// Catmull–Rom cubic through the grid points around s: C¹, exact for quadratics, and at 5 points
// per wavelength still passes 99 % of the amplitude (linear interpolation: 87 %).
double TrackProfile::height(double s) const {
  const std::size_t n = z_.size();
  const double u = wrap(s / dx_, static_cast<double>(n));
  std::size_t i = static_cast<std::size_t>(u);
  if (i >= n) i = 0;  // u rounded up to n
  const double t = u - static_cast<double>(i);
  const std::size_t i2 = i + 1 < n ? i + 1 : i + 1 - n, i3 = i + 2 < n ? i + 2 : i + 2 - n;
  const double p0 = z_[i == 0 ? n - 1 : i - 1], p1 = z_[i], p2 = z_[i2], p3 = z_[i3];
  return p1 + 0.5 * t * (p2 - p0 + t * (2 * p0 - 5 * p1 + 4 * p2 - p3 + t * (3 * (p1 - p2) + p3 - p0)));
}

double TrackProfile::slope(double s) const {
  const std::size_t n = z_.size();
  const double u = wrap(s / dx_, static_cast<double>(n));
  std::size_t i = static_cast<std::size_t>(u);
  if (i >= n) i = 0;
  const double t = u - static_cast<double>(i);
  const std::size_t i2 = i + 1 < n ? i + 1 : i + 1 - n, i3 = i + 2 < n ? i + 2 : i + 2 - n;
  const double p0 = z_[i == 0 ? n - 1 : i - 1], p1 = z_[i], p2 = z_[i2], p3 = z_[i3];
  return 0.5 * (p2 - p0 + t * (2 * (2 * p0 - 5 * p1 + 4 * p2 - p3) + 3 * t * (3 * (p1 - p2) + p3 - p0))) / dx_;
}

}  // namespace paxsense::track
