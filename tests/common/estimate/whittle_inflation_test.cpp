#include "common/estimate/whittle_inflation.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "common/dsp/welch.hpp"
#include "common/dsp/welch_correlation.hpp"

using paxsense::estimate::whittle_variance_inflation;

TEST_CASE("Whittle variance inflation: the quadratic form and the nuisance projection", "[estimate][whittle]") {
  const std::vector<double> g{1, 2, 3, 4};
  CHECK(whittle_variance_inflation(g, {}, {1.0}) == Approx(1.0));
  CHECK(whittle_variance_inflation(g, {}, {1.5}) == Approx(1.5));
  // c = {1, 0.5}: (Σ g² + 2·0.5·Σ g_k g_{k+1}) / Σ g² = (30 + 20) / 30.
  CHECK(whittle_variance_inflation(g, {}, {1.0, 0.5}) == Approx(50.0 / 30.0));
  // Against a constant nuisance g⊥ = g − 2.5 = {−1.5, −0.5, 0.5, 1.5}: (5 + (0.75 − 0.25 + 0.75)) / 5.
  CHECK(whittle_variance_inflation(g, {{1, 1, 1, 1}}, {1.0, 0.5}) == Approx(6.25 / 5.0));
  // A parameter the nuisances explain fully has no information to inflate; a repeated nuisance
  // is skipped.
  CHECK(whittle_variance_inflation(g, {{1, 1, 1, 1}, {0, 1, 2, 3}}, {1.0, 0.5}) == 1.0);
  CHECK(whittle_variance_inflation(g, {{1, 1, 1, 1}, {2, 2, 2, 2}}, {1.0, 0.5}) == Approx(6.25 / 5.0));
  CHECK_THROWS_AS(whittle_variance_inflation(g, {{1, 1}}, {1.0}), std::invalid_argument);
}

TEST_CASE("Whittle variance inflation predicts a Welch fit's scatter", "[estimate][whittle]") {
  // White noise through the pipeline's Welch (Hann, 50 %): fit E_k = a·exp(θ·x_k) over 40 bins by
  // Whittle (Newton in ln a and θ), 300 times. The fits' variance of θ against the Whittle
  // bound 1/(K Σ x⊥²) is the inflation, which the function must predict.
  const std::size_t nperseg = 256, n_avg = 12, lo = 20, nb = 40, reps = 300;
  std::vector<double> x(nb);
  for (std::size_t k = 0; k < nb; ++k) x[k] = (static_cast<double>(k) - 0.5 * (nb - 1)) / static_cast<double>(nb);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 1.0);
  double sum = 0, sum2 = 0;
  for (std::size_t r = 0; r < reps; ++r) {
    paxsense::dsp::WelchAccumulator w(paxsense::dsp::WelchOptions{100.0, nperseg, -1});
    std::vector<double> s(nperseg / 2 * (n_avg + 1));
    for (double& v : s) v = noise(rng);
    w.push(s.data(), s.size());
    const auto psd = w.psd();
    double la = std::log(psd[lo]), th = 0;
    for (int it = 0; it < 30; ++it) {
      double g0 = 0, g1 = 0, h00 = 0, h01 = 0, h11 = 0;  // gradient and expected Hessian
      for (std::size_t k = 0; k < nb; ++k) {
        const double e = std::exp(la + th * x[k]), u = 1 - psd[lo + k] / e;
        g0 += u, g1 += u * x[k], h00 += 1, h01 += x[k], h11 += x[k] * x[k];
      }
      const double det = h00 * h11 - h01 * h01;
      la -= (h11 * g0 - h01 * g1) / det;
      th -= (h00 * g1 - h01 * g0) / det;
    }
    sum += th, sum2 += th * th;
  }
  const double var = sum2 / reps - (sum / reps) * (sum / reps);
  double xx = 0;
  for (double v : x) xx += v * v;  // x has mean 0: already orthogonal to the level
  const double crb = 1.0 / (static_cast<double>(n_avg) * xx);
  const std::vector<double> ones(nb, 1.0);
  const double f = whittle_variance_inflation(x, {ones}, paxsense::dsp::hann_welch_bin_covariance(nperseg, n_avg));
  INFO("measured variance / Whittle bound " << var / crb << ", predicted " << f);
  CHECK(f > 1.8);  // a smooth gradient: neighbouring bins nearly double the variance
  CHECK(var / crb == Approx(f).epsilon(0.2));  // sd of a 300-fit variance ≈ 8 %
}
