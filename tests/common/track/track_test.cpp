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

TEST_CASE("realised profile has the spectrum's variance and is repeatable by seed", "[track]") {
  const auto spec = TrackSpectrum::fra(4);
  TrackProfile a(spec, 3000, 11), b(spec, 3000, 11), c(spec, 3000, 12);
  CHECK(a.height(1234.5) == b.height(1234.5));
  CHECK(a.height(1234.5) != c.height(1234.5));
  const double w_lo = 2 * std::numbers::pi / kMaxWavelengthM, w_hi = 2 * std::numbers::pi / 0.25;
  double expect = 0;
  for (double w = w_lo; w < w_hi; w += 1e-5) expect += spec.spatial(w) * 1e-5;
  double var = 0, mean = 0;
  const auto& z = a.samples();
  for (double v : z) mean += v;
  mean /= static_cast<double>(z.size());
  for (double v : z) var += (v - mean) * (v - mean);
  var /= static_cast<double>(z.size());
  CHECK(var == Approx(expect).epsilon(0.02));
  const double h = 1e-5;
  CHECK(a.slope(100.013) == Approx((a.height(100.013 + h) - a.height(100.013 - h)) / (2 * h)).epsilon(1e-5));
  CHECK(a.height(10 * a.dx_m()) == Approx(a.samples()[10]).epsilon(1e-12));  // passes through the grid
}
