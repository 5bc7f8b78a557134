#include "common/dsp/welch.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "test_paths.hpp"

using paxsense::dsp::WelchAccumulator;

namespace {
struct Reference {
  double fs;
  std::size_t nperseg, noverlap;
  std::vector<double> x, psd;
};

Reference load(const std::string& name) {
  std::ifstream f(std::string(PAXSENSE_TEST_DATA_DIR) + "/welch_" + name + ".txt");
  REQUIRE(f);
  Reference r;
  std::size_t n, bins;
  f >> r.fs >> r.nperseg >> r.noverlap >> n >> bins;
  r.x.resize(n);
  for (auto& v : r.x) f >> v;
  r.psd.resize(bins);
  for (auto& v : r.psd) f >> v;
  REQUIRE(f);
  return r;
}

// Relative error per bin; bins the reference holds at rounding level (the mean-removed DC bin)
// are compared absolutely against 1e-12 of the spectrum's peak instead.
double worst_error(const std::vector<double>& got, const std::vector<double>& want) {
  REQUIRE(got.size() == want.size());
  double peak = 0, worst = 0;
  for (double v : want) peak = std::max(peak, v);
  for (std::size_t k = 0; k < want.size(); ++k) {
    const double e = want[k] > 1e-12 * peak ? std::fabs(got[k] - want[k]) / want[k] : std::fabs(got[k] - want[k]) / peak;
    worst = std::max(worst, e);
  }
  return worst;
}
}  // namespace

TEST_CASE("Welch equals scipy.signal.welch to 1e-9 per bin", "[welch]") {
  for (const char* name : {"n256_even", "n256_oddlen", "n1024", "n1000_nonpow2", "n255_oddseg"}) {
    INFO("case " << name);
    const Reference r = load(name);
    SECTION(std::string("one push ") + name) {
      WelchAccumulator w({r.fs, r.nperseg, static_cast<long>(r.noverlap)});
      w.push(r.x.data(), r.x.size());
      CHECK(w.segments() == (r.x.size() - r.noverlap) / (r.nperseg - r.noverlap));
      CHECK(worst_error(w.psd(), r.psd) <= 1e-9);
    }
    SECTION(std::string("ragged chunks ") + name) {
      WelchAccumulator w({r.fs, r.nperseg, static_cast<long>(r.noverlap)});
      std::mt19937 rng(7);
      std::size_t i = 0;
      while (i < r.x.size()) {
        const std::size_t n = std::min<std::size_t>(std::uniform_int_distribution<std::size_t>(1, 3 * r.nperseg)(rng), r.x.size() - i);
        w.push(r.x.data() + i, n);
        i += n;
      }
      CHECK(worst_error(w.psd(), r.psd) <= 1e-9);
    }
    SECTION(std::string("sample by sample ") + name) {
      WelchAccumulator w({r.fs, r.nperseg, static_cast<long>(r.noverlap)});
      for (double v : r.x) w.push(v);
      CHECK(worst_error(w.psd(), r.psd) <= 1e-9);
    }
  }
}

TEST_CASE("Welch of white noise has the right level and frequencies", "[welch]") {
  const double fs = 200, sigma = 0.5;
  WelchAccumulator w({fs, 512, -1});
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n(0, sigma);
  std::vector<double> x(200000);
  for (auto& v : x) v = n(rng) + 3.0;  // offset removed per segment
  w.push(x.data(), x.size());
  const auto p = w.psd();
  const auto f = w.frequencies();
  CHECK(f[1] == Approx(fs / 512));
  CHECK(f.back() == Approx(fs / 2));
  double mean = 0;
  for (std::size_t k = 5; k + 5 < p.size(); ++k) mean += p[k];
  mean /= static_cast<double>(p.size() - 10);
  // One-sided density of white noise: 2 σ² / fs.
  CHECK(mean == Approx(2 * sigma * sigma / fs).epsilon(0.02));
}

TEST_CASE("Welch reset and bad options", "[welch]") {
  WelchAccumulator w({100, 64, -1});
  std::vector<double> x(640, 1.0);
  w.push(x.data(), x.size());
  CHECK(w.segments() == 19);
  w.reset();
  CHECK(w.segments() == 0);
  CHECK(w.psd()[3] == 0.0);
  CHECK_THROWS_AS(WelchAccumulator({0, 64, -1}), std::invalid_argument);
  CHECK_THROWS_AS(WelchAccumulator({100, 1, -1}), std::invalid_argument);
  CHECK_THROWS_AS(WelchAccumulator({100, 64, 64}), std::invalid_argument);
}
