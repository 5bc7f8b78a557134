// The exact search: −ℓ evaluated on the model itself (WelchModel), the level profiled out by
// Newton in ln a; the reference the table search is measured against, the likelihood at a point
// (neg_log_likelihood, whittle_neg_log_likelihood) and the model PSD for plots.
#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "common/estimate/estimator.hpp"
#include "common/estimate/search_terms.hpp"
#include "common/estimate/welch_model.hpp"
#include "common/io/imu_sample.hpp"

namespace paxsense::estimate {
using namespace detail;
namespace {

// K Σ_k [ln(a m_k + N0) + P_k/(a m_k + N0)] + the level prior, minimised over the level a
// (Newton in ln a, started from the noise-corrected ratio of sums).
double profiled_level_nll(const double* m, const double* p, std::size_t nb, double n0, double k, const LevelPrior& lp, double* level) {
  double num = 0, den = 0;
  for (std::size_t b = 0; b < nb; ++b) {
    num += std::max(p[b] - n0, 0.1 * p[b]);
    den += m[b];
  }
  double la = std::log(std::max(num / den, 1e-300));
  for (int it = 0; it < 8; ++it) {
    const double a = std::exp(la);
    double g = 0, h = 0;
    for (std::size_t b = 0; b < nb; ++b) {
      const double c = a * m[b], e = c + n0, r = p[b];
      g += c * (e - r) / (e * e);
      h += c * (e - r) / (e * e) + c * c / (e * e) - 2 * c * c * (e - r) / (e * e * e);
    }
    const double G = k * g + lp.grad(la), H = k * h + lp.iv;
    double step = H > 0 ? -G / H : -std::copysign(0.5, G);
    step = std::clamp(step, -2.0, 2.0);
    la += step;
    if (std::fabs(step) < 1e-5) break;  // 1e-5 in ln a: far below what moves −ℓ
  }
  const double a = std::exp(la);
  double nll = 0;
  for (std::size_t b = 0; b < nb; ++b) {
    const double e = a * m[b] + n0;
    nll += std::log(e) + p[b] / e;
  }
  if (level) *level = a;
  return k * nll + lp.value(la);
}

// One summary against one bank: evaluates −ℓ(n, V) with the track level profiled out.
class Fit {
 public:
  Fit(const ModelBank& bank, const PsdSummary& s, double noise_floor, const std::optional<Prior>& prior, double ramp_accel = 0,
      const std::optional<TrackPrior>& track = std::nullopt)
      : model_(bank), k_(static_cast<double>(s.n_avg)), n0_(noise_floor), prior_(prior), level_prior_(track) {
    // A PSD over the whole ride (not only its cruise) mixes speeds (WelchModel::over_ride).
    if (!s.cruise_only && ramp_accel > 0) {
      ride_s_ = static_cast<double>(s.ride_end_ms - s.ride_start_ms) / 1000.0;
      ramp_accel_ = ramp_accel;
      ramps_ = ride_ramps(s.final);
    }
    const std::size_t nb = bank.bin_hi() - bank.bin_lo() + 1;
    p_.resize(nb);
    for (std::size_t b = 0; b < nb; ++b) p_[b] = s.psd[bank.bin_lo() + b - s.first_bin];
  }

  // Expected Welch values for a cruise speed v, averaged over the ride's speed profile when the
  // spectrum is of the whole ride.
  const std::vector<double>& profile_model(double n, double v) {
    return ride_s_ > 0 ? model_.over_ride(n, v, ride_s_, ramp_accel_, ramps_) : model_.at(n, v);
  }

  // −ℓ with the level a profiled out (Newton in ln a).
  double eval(double n, double v, double* level = nullptr) {
    const std::vector<double>& m = profile_model(n, v);
    double nll = profiled_level_nll(m.data(), p_.data(), m.size(), n0_, k_, level_prior_, level);
    if (prior_) nll += prior_term(*prior_, n);
    return nll;
  }
  // The deviance over the band (Estimate::deviance_per_bin, summed; saturated_neg_log_likelihood)
  // of eval()'s value at n and the level it fitted, the priors taken off.
  double deviance(double value, double n, double level) const {
    return 2 * (value - (prior_ ? prior_term(*prior_, n) : 0.0) - level_prior_.value(std::log(level)) - saturated_neg_log_likelihood(p_.data(), p_.size(), k_));
  }
  std::size_t bins() const { return p_.size(); }
  // The ramps of the speed profile fitted: 0 for a cruise spectrum (Estimate::ramps).
  int ramps() const { return ride_s_ > 0 ? ramps_ : 0; }

 private:
  WelchModel model_;
  double k_, n0_;
  std::optional<Prior> prior_;
  LevelPrior level_prior_;
  std::vector<double> p_;
  double ride_s_ = 0, ramp_accel_ = 0;
  int ramps_ = 2;
};

// Golden-section minimisation of f on [lo, hi].
template <typename F>
double golden(F&& f, double lo, double hi, int iters, double* best_val) {
  const double r = 0.6180339887498949;
  double a = lo, b = hi, c = b - r * (b - a), d = a + r * (b - a);
  double fc = f(c), fd = f(d);
  for (int i = 0; i < iters; ++i) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - r * (b - a);
      fc = f(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + r * (b - a);
      fd = f(d);
    }
  }
  const double x = fc < fd ? c : d;
  *best_val = std::min(fc, fd);
  return x;
}

}  // namespace

double Estimator::neg_log_likelihood(const PsdSummary& s, double n, double v, double* level) const {
  return whittle_neg_log_likelihood(*bank_for(s), s, n, v, opt_.noise_ug_per_rthz, opt_.ramp_accel_mps2, level);
}

double whittle_neg_log_likelihood(const ModelBank& bank, const PsdSummary& s, double n, double v, double noise_ug, double ramp_accel,
                                  double* level) {
  if (bank.bin_lo() < s.first_bin || bank.bin_hi() >= s.first_bin + s.psd.size() || s.n_avg == 0)
    throw EstimateError("summary spectrum does not cover the estimator band");
  const double nd = noise_ug * 1e-6 * kStandardGravity;
  Fit fit(bank, s, nd * nd, std::nullopt, ramp_accel);
  return fit.eval(n, v, level);
}

std::vector<double> Estimator::model_psd(const PsdSummary& s, double n, double v, double level) const {
  auto bank = bank_for(s);
  const double nd = opt_.noise_ug_per_rthz * 1e-6 * kStandardGravity;
  Fit fit(*bank, s, nd * nd, std::nullopt, opt_.ramp_accel_mps2);
  std::vector<double> out = fit.profile_model(n, v);
  for (double& x : out) x = level * x + nd * nd;
  return out;
}

Estimate Estimator::estimate_exact(const PsdSummary& s, const std::optional<Prior>& prior,
                                   const std::optional<TrackPrior>& track) const {
  auto bank = bank_for(s);
  const double nd = opt_.noise_ug_per_rthz * 1e-6 * kStandardGravity;
  Fit fit(*bank, s, nd * nd, prior, opt_.ramp_accel_mps2, track);
  const double nmax = bank->max_passengers();
  const double v_lo = opt_.min_speed_kmh / 3.6, v_hi = opt_.max_speed_kmh / 3.6;

  // 1. Speed scans at a light, a middle and a heavy load: the wheel-delay comb pins the speed,
  //    and the best few local minima of each scan become candidates.
  std::vector<double> cands;
  for (double n_scan : {nmax / 6, nmax / 2, 5 * nmax / 6}) {
    std::vector<std::pair<double, double>> scan;  // (nll, v)
    for (double v = v_lo; v <= v_hi; v *= 1.003) scan.emplace_back(fit.eval(n_scan, v), v);
    std::vector<std::pair<double, double>> minima;
    for (std::size_t i = 0; i < scan.size(); ++i) {
      const bool left = i == 0 || scan[i].first <= scan[i - 1].first;
      const bool right = i + 1 == scan.size() || scan[i].first <= scan[i + 1].first;
      if (left && right) minima.push_back(scan[i]);
    }
    std::sort(minima.begin(), minima.end());
    for (std::size_t i = 0; i < minima.size() && i < 3; ++i) {
      const double v = minima[i].second;
      const bool dup = std::any_of(cands.begin(), cands.end(), [&](double c) { return std::fabs(c / v - 1) < 0.004; });
      if (!dup) cands.push_back(v);
    }
  }

  // 2. For each speed candidate: load scan, then alternate refinements of V and n.
  double best = kInf, best_n = 0, best_v = cands.empty() ? 15.0 : cands[0];
  std::vector<std::pair<double, double>> modes;  // (−ℓ, n) of each candidate's optimum
  for (double v : cands) {
    double n = 0, val = kInf;
    for (double nn = 0; nn <= nmax; nn += 10) {
      const double e = fit.eval(nn, v);
      if (e < val) val = e, n = nn;
    }
    for (int round = 0; round < 3; ++round) {
      const double span = round == 0 ? 0.006 : 0.002;
      v = golden([&](double vv) { return fit.eval(n, vv); }, v * (1 - span), v * (1 + span), 14, &val);
      const double w = round == 0 ? 12.0 : 4.0;
      n = golden([&](double nn) { return fit.eval(nn, v); }, std::max(0.0, n - w), std::min(nmax, n + w), 16, &val);
    }
    modes.emplace_back(val, n);
    if (val < best) best = val, best_n = n, best_v = v;
  }

  // 3. Profile-likelihood interval in n (speed re-optimised locally at each n).
  auto profile = [&](double n) {
    double val;
    golden([&](double vv) { return fit.eval(n, vv); }, best_v * 0.998, best_v * 1.002, 10, &val);
    return val;
  };
  Inflation inflation;
  {
    double level = 0;
    fit.eval(best_n, best_v, &level);
    auto e_at = [&](double n, double v) {
      std::vector<double> m = fit.profile_model(n, v);
      for (double& x : m) x = level * x + nd * nd;
      return m;
    };
    const double n0 = std::max(0.0, best_n - 2), n1 = std::min(nmax, best_n + 2);
    const std::vector<double> e = e_at(best_n, best_v), e_n0 = e_at(n0, best_v), e_v0 = e_at(best_n, best_v * 0.999);
    std::vector<double> d_load = e_at(n1, best_v), d_speed = e_at(best_n, best_v * 1.001), work(4 * e.size());
    for (std::size_t k = 0; k < e.size(); ++k) d_load[k] -= e_n0[k], d_speed[k] -= e_v0[k];
    inflation = load_variance_inflation(e.data(), d_load.data(), d_speed.data(), e.size(), n1 - n0, nd * nd, s, work.data());
  }
  double cal_sd = 0;
  const double threshold = interval_threshold(s, inflation.f, inflation.information, best_n, &cal_sd);
  auto bound = [&](double dir) {
    double inside = best_n, outside = best_n;
    for (double step = 2.0;; step *= 1.6) {
      outside = std::clamp(best_n + dir * step, 0.0, nmax);
      if (profile(outside) - best > threshold) break;
      inside = outside;
      if (outside <= 0.0 || outside >= nmax) return outside;
    }
    for (int i = 0; i < 7; ++i) {
      const double mid = 0.5 * (inside + outside);
      (profile(mid) - best > threshold ? outside : inside) = mid;
    }
    return 0.5 * (inside + outside);
  };

  Estimate e;
  e.passengers = best_n;
  e.passengers_low = bound(-1);
  e.passengers_high = bound(+1);
  widen_to_modes(modes, best + threshold, &e);
  if (opt_.average_speed_modes) average_over_modes(modes, best, inflation.f, &e);
  e.speed_kmh = best_v * 3.6;
  const double at_estimate = fit.eval(best_n, best_v, &e.track_level);
  e.deviance_per_bin = fit.deviance(at_estimate, best_n, e.track_level) / static_cast<double>(fit.bins());
  e.neg_log_likelihood = best;
  e.variance_inflation = inflation.f;
  e.calibration_sd = cal_sd;
  e.at_bound = best_n < 0.5 || best_n > nmax - 0.5;
  e.ramps = fit.ramps();
  return e;
}

}  // namespace paxsense::estimate
