#include "common/dsp/welch_correlation.hpp"

#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <numbers>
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

namespace {
// `reps` Welch averages of n_avg segments, each over a series of nperseg/2 · (n_avg + 1) samples
// from series(length), and their mean.
struct Averages {
  std::vector<std::vector<double>> psds;
  std::vector<double> mean;
};
template <class Series>
Averages welch_averages(std::size_t reps, std::size_t nperseg, std::size_t n_avg, double fs, Series series) {
  Averages a;
  for (std::size_t r = 0; r < reps; ++r) {
    WelchAccumulator w(WelchOptions{fs, nperseg, -1});
    const std::vector<double> x = series(nperseg / 2 * (n_avg + 1));
    w.push(x.data(), x.size());
    REQUIRE(w.segments() == n_avg);
    a.psds.push_back(w.psd());
  }
  a.mean.assign(nperseg / 2 + 1, 0.0);
  for (const auto& p : a.psds)
    for (std::size_t k = 0; k < a.mean.size(); ++k) a.mean[k] += p[k] / static_cast<double>(reps);
  return a;
}
}  // namespace

TEST_CASE("Hann Welch bin covariance matches white noise's Welch averages", "[dsp][welch]") {
  // 400 Welch averages of 8 segments of white noise: the sample covariance of bins k and k + d,
  // over 60 mid-band bins, against c[d] / n_avg.
  const std::size_t nperseg = 256, n_avg = 8, reps = 400;
  const auto c = hann_welch_bin_covariance(nperseg, n_avg);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  const std::size_t lo = 30, nb = 60;
  const auto [psds, mean] = welch_averages(reps, nperseg, n_avg, 100.0, [&](std::size_t length) {
    std::vector<double> x(length);
    for (double& v : x) v = noise(rng);
    return x;
  });
  for (std::size_t d = 0; d < 4; ++d) {
    double cov = 0;
    for (const auto& p : psds)
      for (std::size_t k = lo; k < lo + nb; ++k) cov += (p[k] / mean[k] - 1) * (p[k + d] / mean[k + d] - 1);
    cov /= static_cast<double>(reps * nb);
    INFO("lag " << d << ": sample " << cov * n_avg << " against " << c[d]);
    CHECK(cov * n_avg == Approx(c[d]).margin(0.08));
  }
}

TEST_CASE("Hann window transform: closed form against the direct sum", "[dsp][welch]") {
  const std::size_t n = 64;
  const auto w = hann_periodic(n);
  CHECK(std::abs(hann_transform(0.0, n) - std::complex<double>(n / 2.0, 0.0)) < 1e-9);
  CHECK(std::abs(hann_transform(1.0, n) - std::complex<double>(-(n / 4.0), 0.0)) < 1e-9);
  CHECK(std::abs(hann_transform(2.0, n)) < 1e-9);
  for (double x : {0.37, -1.5, 2.25, 7.9}) {
    std::complex<double> direct = 0;
    for (std::size_t t = 0; t < n; ++t) direct += w[t] * std::polar(1.0, -2 * std::numbers::pi * x * static_cast<double>(t) / static_cast<double>(n));
    INFO("x = " << x);
    CHECK(std::abs(hann_transform(x, n) - direct) < 1e-9 * n);
  }
}

namespace {
// A uniform grid of `per_bin` points per bin over bins lo … hi of a Welch grid of spacing df.
std::vector<double> fine_grid(double df, std::size_t lo, std::size_t hi, int per_bin) {
  std::vector<double> f;
  for (std::size_t j = 0; j <= (hi - lo) * static_cast<std::size_t>(per_bin); ++j) f.push_back((static_cast<double>(lo) + static_cast<double>(j) / per_bin) * df);
  return f;
}
}  // namespace

TEST_CASE("Welch covariance of a given spectrum: a white one gives the closed forms", "[dsp][welch]") {
  const std::size_t nperseg = 1024;
  const double fs = 100, df = fs / nperseg;
  const auto f = fine_grid(df, 12, 92, 8);
  const std::vector<double> white(f.size(), 3.0);
  for (std::size_t n_avg : {1u, 30u}) {
    const auto c = hann_welch_bin_covariance(nperseg, n_avg);
    const auto w = hann_welch_covariance_of(f, white, fs, nperseg, 40, 20, n_avg);
    for (std::size_t k = 0; k < 20; ++k) {
      CHECK(w.expected[k] == Approx(w.expected[0]).epsilon(1e-6));
      for (std::size_t d = 0; d < 4 && k + d < 20; ++d) {
        INFO("n_avg " << n_avg << " bin " << k << " offset " << d);
        CHECK(w.at(k, k + d) == Approx(c[d]).margin(2e-3));
        CHECK(w.at(k + d, k) == w.at(k, k + d));
      }
    }
  }
  CHECK_THROWS_AS(hann_welch_covariance_of(f, std::vector<double>(3, 1.0), fs, nperseg, 40, 20, 1), std::invalid_argument);
  CHECK_THROWS_AS(hann_welch_covariance_of(f, white, fs, nperseg, 40, 0, 1), std::invalid_argument);
}

TEST_CASE("Welch covariance of a given spectrum: a comb a few bins wide, against simulated Welch averages", "[dsp][welch]") {
  // x[t] = e[t] + e[t − D] (white e): PSD ∝ 2 + 2 cos(2π f D / fs), a comb of period nperseg/D = 5
  // bins, whose notches make neighbouring bins correlate unlike a smooth spectrum's. 400 Welch
  // averages of 6 segments; per bin and offset, the sample covariance against the prediction.
  const std::size_t nperseg = 256, n_avg = 6, reps = 400, D = nperseg / 5, lo = 30, nb = 40;
  const double fs = 100, df = fs / nperseg;
  const auto f = fine_grid(df, lo - 10, lo + nb + 10, 16);
  std::vector<double> comb(f.size());
  for (std::size_t j = 0; j < f.size(); ++j) comb[j] = 2 + 2 * std::cos(2 * std::numbers::pi * f[j] * static_cast<double>(D) / fs);
  const auto pred = hann_welch_covariance_of(f, comb, fs, nperseg, lo, nb, n_avg);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 1.0);
  const auto [psds, mean] = welch_averages(reps, nperseg, n_avg, fs, [&](std::size_t length) {
    std::vector<double> e(length + D), x(length);
    for (double& v : e) v = noise(rng);
    for (std::size_t t = 0; t < x.size(); ++t) x[t] = e[t + D] + e[t];
    return x;
  });
  // The expected values follow the comb, smoothed by the window, as the averages do.
  double sum_e = 0, sum_m = 0, lo_e = 1e300, hi_e = 0;
  for (std::size_t k = 0; k < nb; ++k) sum_e += pred.expected[k], sum_m += mean[lo + k];
  for (std::size_t k = 0; k < nb; ++k) {
    CHECK(pred.expected[k] / sum_e == Approx(mean[lo + k] / sum_m).epsilon(0.08));
    lo_e = std::min(lo_e, pred.expected[k]), hi_e = std::max(hi_e, pred.expected[k]);
  }
  CHECK(lo_e < 0.8 * hi_e);
  // The sample covariance, averaged over the bins at the same place in the comb (five phases),
  // against the prediction there; and the prediction differs from the smooth spectrum's.
  const auto smooth = hann_welch_bin_covariance(nperseg, n_avg);
  double furthest = 0;
  for (std::size_t phase = 0; phase < 5; ++phase)
    for (std::size_t d = 0; d < 3; ++d) {
      double sample = 0, predicted = 0;
      int count = 0;
      for (std::size_t k = phase; k + d < nb; k += 5, ++count) {
        double cov = 0;
        for (const auto& p : psds) cov += (p[lo + k] / mean[lo + k] - 1) * (p[lo + k + d] / mean[lo + k + d] - 1);
        sample += cov / reps * n_avg;
        predicted += pred.at(k, k + d);
      }
      sample /= count, predicted /= count;
      INFO("comb phase " << phase << ", offset " << d << ": sample " << sample << " against " << predicted);
      CHECK(sample == Approx(predicted).margin(0.08));
      furthest = std::max(furthest, std::fabs(predicted - smooth[d]));
    }
  CHECK(furthest > 0.2);
}
