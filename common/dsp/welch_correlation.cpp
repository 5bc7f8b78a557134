#include "common/dsp/welch_correlation.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <map>
#include <mutex>
#include <numbers>
#include <stdexcept>

#include "common/dsp/window.hpp"

namespace paxsense::dsp {
namespace {

// |ρ(d, lag)|² for d = 0..max_lag and lag = 0..lags−1 (row-major by lag), and the number of lags
// at which segments still share samples.
struct Rho2 {
  std::size_t lags = 0, max_lag = 0;
  std::vector<double> v;  // v[lag * (max_lag + 1) + d]
  double at(std::size_t d, std::size_t lag) const { return v[lag * (max_lag + 1) + d]; }
};

Rho2 rho2(const std::vector<double>& w, std::size_t step, std::size_t max_lag) {
  const std::size_t n = w.size();
  double energy = 0;
  for (double x : w) energy += x * x;
  Rho2 r;
  r.max_lag = max_lag;
  r.lags = (n + step - 1) / step;  // lags with overlap: lag·step < n
  r.v.assign(r.lags * (max_lag + 1), 0.0);
  for (std::size_t lag = 0; lag < r.lags; ++lag) {
    const std::size_t shift = lag * step;
    for (std::size_t d = 0; d <= max_lag; ++d) {
      double re = 0, im = 0;
      for (std::size_t i = shift; i < n; ++i) {
        const double p = w[i] * w[i - shift], ph = -2.0 * std::numbers::pi * static_cast<double>(d * i % n) / static_cast<double>(n);
        re += p * std::cos(ph), im += p * std::sin(ph);
      }
      r.v[lag * (max_lag + 1) + d] = (re * re + im * im) / (energy * energy);
    }
  }
  return r;
}

std::vector<double> sum_over_lags(const Rho2& r, std::size_t n_avg) {
  std::vector<double> c(r.max_lag + 1, 0.0);
  const double k = static_cast<double>(n_avg);
  for (std::size_t d = 0; d <= r.max_lag; ++d) {
    c[d] = r.at(d, 0);
    for (std::size_t lag = 1; lag < r.lags && lag < n_avg; ++lag) c[d] += 2.0 * (1.0 - static_cast<double>(lag) / k) * r.at(d, lag);
  }
  return c;
}

}  // namespace

std::vector<double> welch_bin_covariance(const std::vector<double>& w, std::size_t step, std::size_t n_avg, std::size_t max_lag) {
  if (w.empty() || step == 0 || n_avg == 0) throw std::invalid_argument("welch_bin_covariance: empty window, step 0 or no segments");
  return sum_over_lags(rho2(w, step, max_lag), n_avg);
}

std::vector<double> hann_welch_bin_covariance(std::size_t nperseg, std::size_t n_avg, std::size_t max_lag) {
  if (nperseg < 2 || n_avg == 0) throw std::invalid_argument("hann_welch_bin_covariance: nperseg < 2 or no segments");
  // The estimator asks once per estimate, nearly always for the same grid: each thread keeps the
  // last one it used, and takes the shared cache's lock only for another.
  thread_local std::size_t last_n = 0, last_lag = 0;
  thread_local const Rho2* last = nullptr;
  if (last == nullptr || last_n != nperseg || last_lag != max_lag) {
    static std::mutex mu;
    static std::map<std::pair<std::size_t, std::size_t>, Rho2> cache;  // (nperseg, max_lag); nodes never move
    std::lock_guard lock(mu);
    auto it = cache.find({nperseg, max_lag});
    if (it == cache.end()) it = cache.emplace(std::pair{nperseg, max_lag}, rho2(hann_periodic(nperseg), nperseg - nperseg / 2, max_lag)).first;
    last = &it->second, last_n = nperseg, last_lag = max_lag;
  }
  return sum_over_lags(*last, n_avg);
}

std::complex<double> hann_transform(double x, std::size_t nperseg) {
  const double n = static_cast<double>(nperseg);
  auto dirichlet = [n](double y) {  // Σ_t e^{−2πi y t/N}
    const double s = std::sin(std::numbers::pi * y / n);
    if (std::fabs(s) < 1e-12) return std::complex<double>(n, 0.0);  // y = 0
    return std::polar(std::sin(std::numbers::pi * y) / s, -std::numbers::pi * y * (n - 1) / n);
  };
  return 0.5 * dirichlet(x) - 0.25 * dirichlet(x - 1) - 0.25 * dirichlet(x + 1);
}

WelchCovariance hann_welch_covariance_of(const std::vector<double>& fine_hz, const std::vector<double>& psd, double fs_hz,
                                         std::size_t nperseg, std::size_t bin_lo, std::size_t bins, std::size_t n_avg,
                                         std::size_t max_offset) {
  if (fine_hz.size() != psd.size() || fine_hz.size() < 2 || nperseg < 2 || n_avg == 0 || bins == 0 || !(fs_hz > 0))
    throw std::invalid_argument("hann_welch_covariance_of: bad grid, window or segment count");
  const double df = fs_hz / static_cast<double>(nperseg);
  const std::size_t step = nperseg - nperseg / 2, mf = fine_hz.size();
  std::vector<std::complex<double>> w(bins * mf), shift(mf);
  for (std::size_t k = 0; k < bins; ++k)
    for (std::size_t j = 0; j < mf; ++j) w[k * mf + j] = hann_transform(static_cast<double>(bin_lo + k) - fine_hz[j] / df, nperseg);
  for (std::size_t j = 0; j < mf; ++j) shift[j] = std::polar(1.0, -2 * std::numbers::pi * fine_hz[j] * static_cast<double>(step) / fs_hz);
  // Segments share samples up to lag ⌈N/step⌉ − 1 (one lag at 50 % overlap).
  const std::size_t lags = std::min<std::size_t>((nperseg + step - 1) / step, n_avg);
  auto cov = [&](std::size_t k, std::size_t l, std::size_t lag) {
    std::complex<double> acc = 0;
    const std::complex<double>*wk = &w[k * mf], *wl = &w[l * mf];
    for (std::size_t j = 0; j < mf; ++j) {
      std::complex<double> t = psd[j] * wk[j] * std::conj(wl[j]);
      for (std::size_t i = 0; i < lag; ++i) t *= shift[j];
      acc += t;
    }
    return acc;
  };
  WelchCovariance out;
  out.bins = bins;
  out.expected.resize(bins);
  out.matrix.assign(bins * bins, 0.0);
  for (std::size_t k = 0; k < bins; ++k) out.expected[k] = cov(k, k, 0).real();
  const double K = static_cast<double>(n_avg);
  for (std::size_t k = 0; k < bins; ++k)
    for (std::size_t l = k; l < bins && l <= k + max_offset; ++l) {
      double v = std::norm(cov(k, l, 0));
      for (std::size_t lag = 1; lag < lags; ++lag) v += (1 - static_cast<double>(lag) / K) * (std::norm(cov(k, l, lag)) + std::norm(cov(l, k, lag)));
      out.matrix[k * bins + l] = out.matrix[l * bins + k] = v / (out.expected[k] * out.expected[l]);
    }
  return out;
}

}  // namespace paxsense::dsp
