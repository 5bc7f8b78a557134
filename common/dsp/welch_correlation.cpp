#include "common/dsp/welch_correlation.hpp"

#include <cmath>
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

}  // namespace paxsense::dsp
