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
std::size_t next_pow2(std::size_t n) {
  std::size_t p = 1;
  while (p < n) p <<= 1;
  return p;
}
}  // namespace

TrackProfile::TrackProfile(const TrackSpectrum& spectrum, double length_m, std::uint64_t seed, double dx_m,
                           double margin_m, double min_wavelength_m)
    : dx_(dx_m) {
  if (!(min_wavelength_m >= 4 * dx_m)) throw std::invalid_argument("track profile: min wavelength must be >= 4 dx");
  if (!(length_m > 0) || !(dx_m > 0)) throw std::invalid_argument("track profile: length and dx must be > 0");
  const double need = std::max(length_m + margin_m, 2.0 * kMaxWavelengthM);
  const std::size_t n = next_pow2(static_cast<std::size_t>(std::ceil(need / dx_m)));
  const double period = dx_m * static_cast<double>(n);
  const double d_omega = 2.0 * std::numbers::pi / period;
  const double w_lo = 2.0 * std::numbers::pi / kMaxWavelengthM, w_hi = 2.0 * std::numbers::pi / min_wavelength_m;

  // Half-complex spectrum X[m], z[i] = Σ_m a_m cos(Ω_m x_i + φ_m) = Re Σ_m a_m e^{iφ} e^{iΩ x}.
  std::vector<std::complex<double>> spec(n / 2 + 1, 0.0);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * std::numbers::pi);
  for (std::size_t m = 1; m < n / 2; ++m) {
    const double w = d_omega * static_cast<double>(m);
    const double phi = phase(rng);  // drawn for every bin so the band edges do not shift the phases
    if (w < w_lo || w > w_hi) continue;
    const double a = std::sqrt(2.0 * spectrum.spatial(w) * d_omega);
    // c2r computes z[i] = Σ_k X[k] e^{+2πi k i/n} with the Hermitian half doubled implicitly,
    // so put a/2·e^{iφ} to get a·cos(Ω x + φ).
    spec[m] = std::polar(a / 2.0, phi);
  }
  z_.assign(n, 0.0);
  std::vector<double> out(n);
  std::lock_guard lock(dsp::fftw_planner_mutex());
  fftw_plan p = fftw_plan_dft_c2r_1d(static_cast<int>(n), reinterpret_cast<fftw_complex*>(spec.data()), out.data(),
                                     FFTW_ESTIMATE);
  fftw_execute(p);
  fftw_destroy_plan(p);
  z_ = std::move(out);
}

namespace {
// Grid coordinate of s wrapped into [0, n): floor instead of fmod (this runs per wheel per step).
inline double wrap(double u, double n) { return u - n * std::floor(u / n); }
}  // namespace

double TrackProfile::height(double s) const {
  const std::size_t n = z_.size();  // a power of two
  const double u = wrap(s / dx_, static_cast<double>(n));
  const auto i = static_cast<std::size_t>(u) & (n - 1);
  const double f = u - std::floor(u);
  return z_[i] * (1.0 - f) + z_[(i + 1) & (n - 1)] * f;
}

double TrackProfile::slope(double s) const {
  const std::size_t n = z_.size();
  const auto i = static_cast<std::size_t>(wrap(s / dx_, static_cast<double>(n))) & (n - 1);
  return (z_[(i + 1) & (n - 1)] - z_[i]) / dx_;
}

}  // namespace paxsense::track
