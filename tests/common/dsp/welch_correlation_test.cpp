#include "common/dsp/welch_correlation.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "common/dsp/welch.hpp"
#include "common/dsp/window.hpp"

using namespace paxsense::dsp;

TEST_CASE("Hann Welch bin covariance: closed forms", "[dsp][welch]") {
  // One segment: only the window's own leakage, |ρ(1)|² = (2/3)², |ρ(2)|² = (1/6)², nothing beyond.
  const auto one = hann_welch_bin_covariance(1024, 1);
  CHECK(one[0] == Approx(1.0));
  CHECK(one[1] == Approx(4.0 / 9.0).epsilon(1e-9));
  CHECK(one[2] == Approx(1.0 / 36.0).epsilon(1e-9));
  CHECK(one[3] == Approx(0.0).margin(1e-12));
  // Many segments at 50 % overlap: neighbours share half their samples, where the product of the
  // two windows is sin²cos²: Σ = N/16 against Σ w² = 3N/8, so |ρ(0, 1)|² = 1/36.
  const auto many = hann_welch_bin_covariance(1024, 100000);
  CHECK(many[0] == Approx(1.0 + 2.0 / 36.0).epsilon(1e-4));
  // Without overlap segments are independent: the one-segment values for any count.
  const auto apart = welch_bin_covariance(hann_periodic(256), 256, 40);
  CHECK(apart[0] == Approx(1.0));
  CHECK(apart[1] == Approx(4.0 / 9.0).epsilon(1e-9));
  CHECK_THROWS_AS(welch_bin_covariance({}, 1, 1), std::invalid_argument);
  CHECK_THROWS_AS(hann_welch_bin_covariance(1024, 0), std::invalid_argument);
}

TEST_CASE("Hann Welch bin covariance matches white noise's Welch averages", "[dsp][welch]") {
  // 400 Welch averages of 8 segments of white noise: the sample covariance of bins k and k + d,
  // over 60 mid-band bins, against c[d] / n_avg.
  const std::size_t nperseg = 256, n_avg = 8, reps = 400;
  const auto c = hann_welch_bin_covariance(nperseg, n_avg);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  const std::size_t lo = 30, nb = 60;
  std::vector<std::vector<double>> psds;
  for (std::size_t r = 0; r < reps; ++r) {
    WelchAccumulator w(WelchOptions{100.0, nperseg, -1});
    std::vector<double> x(nperseg / 2 * (n_avg + 1));
    for (double& v : x) v = noise(rng);
    w.push(x.data(), x.size());
    REQUIRE(w.segments() == n_avg);
    psds.push_back(w.psd());
  }
  std::vector<double> mean(nperseg / 2 + 1, 0.0);
  for (const auto& p : psds)
    for (std::size_t k = 0; k < mean.size(); ++k) mean[k] += p[k] / reps;
  for (std::size_t d = 0; d < 4; ++d) {
    double cov = 0;
    for (const auto& p : psds)
      for (std::size_t k = lo; k < lo + nb; ++k) cov += (p[k] / mean[k] - 1) * (p[k + d] / mean[k + d] - 1);
    cov /= static_cast<double>(reps * nb);
    INFO("lag " << d << ": sample " << cov * n_avg << " against " << c[d]);
    CHECK(cov * n_avg == Approx(c[d]).margin(0.08));
  }
}
