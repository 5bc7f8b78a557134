#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "common/track/profile.hpp"
#include "common/track/track_psd.hpp"

using namespace paxsense::track;

TEST_CASE("FRA spectrum constants and units", "[track]") {
  CHECK(fra_av_m2_rad(1) == Approx(1.2107e-4));
  CHECK(fra_av_m2_rad(6) == Approx(0.0339e-4));
  CHECK_THROWS_AS(fra_av_m2_rad(0), std::invalid_argument);
  CHECK_THROWS_AS(fra_av_m2_rad(7), std::invalid_argument);
  const auto plain = TrackSpectrum::fra(4, false);
  // k·A_v·Ω_c²/(Ω²(Ω²+Ω_c²)) at Ω = Ω_c: k·A_v/(2Ω_c²).
  CHECK(plain.spatial(kOmegaC) == Approx(0.25 * 0.5376e-4 / (2 * kOmegaC * kOmegaC)));
  const auto cut = TrackSpectrum::fra(4, true);
  CHECK(cut.spatial(1e-4) < 1e3 * cut.spatial(kOmegaR));  // finite at low Ω with the cut-off
  // Time-domain conversion conserves variance: ∫S_f df = ∫S(Ω) dΩ over the same band.
  const double v = 20;
  double a = 0, b = 0;
  for (double om = 0.1; om < 2.0; om += 1e-4) a += cut.spatial(om) * 1e-4;
  for (double f = 0.1 * v / (2 * std::numbers::pi); f < 2.0 * v / (2 * std::numbers::pi); f += 1e-4) b += cut.temporal_hz(f, v) * 1e-4;
  CHECK(b == Approx(a).epsilon(1e-3));
}

namespace {
double band_variance(const TrackSpectrum& spec) {
  const double w_lo = 2 * std::numbers::pi / kMaxWavelengthM, w_hi = 2 * std::numbers::pi / 0.25;
  double expect = 0;
  for (double w = w_lo; w < w_hi; w += 1e-5) expect += spec.spatial(w) * 1e-5;
  return expect;
}
double sample_variance(const std::vector<double>& z) {
  double var = 0, mean = 0;
  for (double v : z) mean += v;
  mean /= static_cast<double>(z.size());
  for (double v : z) var += (v - mean) * (v - mean);
  return var / static_cast<double>(z.size());
}
}  // namespace

TEST_CASE("an exact-spectrum profile has the spectrum's variance and is repeatable by seed", "[track]") {
  const auto spec = TrackSpectrum::fra(4);
  const auto kind = Realisation::kExactSpectrum;
  TrackProfile a(spec, 3000, 11, 0.05, 60, 0.25, kind), b(spec, 3000, 11, 0.05, 60, 0.25, kind), c(spec, 3000, 12, 0.05, 60, 0.25, kind);
  CHECK(a.height(1234.5) == b.height(1234.5));
  CHECK(a.height(1234.5) != c.height(1234.5));
  CHECK(sample_variance(a.samples()) == Approx(band_variance(spec)).epsilon(0.02));
  const double h = 1e-5;
  CHECK(a.slope(100.013) == Approx((a.height(100.013 + h) - a.height(100.013 - h)) / (2 * h)).epsilon(1e-5));
  CHECK(a.height(10 * a.dx_m()) == Approx(a.samples()[10]).epsilon(1e-12));  // passes through the grid
}

TEST_CASE("a Gaussian profile scatters about the spectrum as a Gaussian process does", "[track]") {
  const auto spec = TrackSpectrum::fra(4);
  TrackProfile a(spec, 3000, 11), b(spec, 3000, 11), c(spec, 3000, 12);
  CHECK(a.height(1234.5) == b.height(1234.5));
  CHECK(a.height(1234.5) != c.height(1234.5));
  // The periodogram of one realisation, per wavenumber m against its mean power a_m² = 2·S·ΔΩ:
  // for a Gaussian process the ratio is exponential (mean 1, variance 1); for the exact-spectrum
  // form it is 1 everywhere. Over the wavelengths 0.5–5 m (the band the carbody hears).
  const auto& z = a.samples();
  const std::size_t n = z.size();
  const double period = a.period_m(), d_omega = 2 * std::numbers::pi / period;
  double sum = 0, sum2 = 0;
  int count = 0;
  for (std::size_t m = static_cast<std::size_t>(period / 5.0); m <= static_cast<std::size_t>(period / 0.5); m += 7) {
    // One DFT coefficient by direct sum (every 7th wavenumber: ~800 of them).
    double re = 0, im = 0;
    const double w = 2 * std::numbers::pi * static_cast<double>(m) / static_cast<double>(n);
    for (std::size_t i = 0; i < n; ++i) re += z[i] * std::cos(w * static_cast<double>(i)), im -= z[i] * std::sin(w * static_cast<double>(i));
    const double amp = 2.0 * std::hypot(re, im) / static_cast<double>(n);  // the cosine amplitude at Ω_m
    const double r = amp * amp / (2 * spec.spatial(d_omega * static_cast<double>(m)) * d_omega);
    sum += r, sum2 += r * r;
    ++count;
  }
  const double mean = sum / count, var = sum2 / count - mean * mean;
  REQUIRE(count > 500);
  CHECK(mean == Approx(1.0).margin(0.12));  // sd of the mean ≈ 1/√count ≈ 0.035
  CHECK(var == Approx(1.0).margin(0.35));   // the exact-spectrum form gives 0
  // Over many seeds the variance is the spectrum's (one realisation's is dominated by its few
  // longest wavelengths and scatters by tens of percent).
  double mean_var = 0;
  const int seeds = 24;
  for (int k = 0; k < seeds; ++k) mean_var += sample_variance(TrackProfile(spec, 700, 100 + k).samples()) / seeds;
  CHECK(mean_var == Approx(band_variance(spec)).epsilon(0.15));
}
