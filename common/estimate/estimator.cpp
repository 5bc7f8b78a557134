#include "common/estimate/estimator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>

#include "common/io/imu_sample.hpp"
#include "common/track/track_psd.hpp"

namespace paxsense::estimate {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// One summary against one bank: evaluates −ℓ(n, V) with the track level profiled out.
class Fit {
 public:
  Fit(const ModelBank& bank, const PsdSummary& s, double noise_floor, const std::optional<Prior>& prior, double ramp_accel = 0)
      : bank_(bank), k_(static_cast<double>(s.n_avg)), n0_(noise_floor), prior_(prior) {
    // A PSD over the whole ride (not only its cruise) mixes speeds: model it as the time average
    // over ramps at ramp_accel up to the cruise speed, the cruise, and the braking ramp.
    if (!s.cruise_only && ramp_accel > 0) {
      ride_s_ = static_cast<double>(s.ride_end_ms - s.ride_start_ms) / 1000.0;
      ramp_accel_ = ramp_accel;
    }
    const std::size_t nb = bank.bin_hi() - bank.bin_lo() + 1;
    p_.resize(nb);
    for (std::size_t b = 0; b < nb; ++b) p_[b] = s.psd[bank.bin_lo() + b - s.first_bin];
    fine_.resize(bank.fine_size());
    m_.resize(nb);
  }

  // The per-wheel responses interpolated at n, kept while n stays the same (speed scans and
  // refinements in V evaluate many speeds at one load).
  const std::complex<double>* responses_at(double n) {
    if (n == hn_n_) return hn_.data();
    const std::size_t mf = bank_.fine_size();
    double u = std::clamp((n - bank_.n_lo()) / bank_.n_step(), 0.0, static_cast<double>(bank_.grid_size() - 1));
    std::size_t g = std::min(static_cast<std::size_t>(u), bank_.grid_size() - 2);
    const double t = u - static_cast<double>(g);
    const std::complex<double>* A = bank_.grid_row(g);
    const std::complex<double>* B = bank_.grid_row(g + 1);
    hn_.resize(4 * mf);
    for (std::size_t k = 0; k < 4 * mf; ++k) hn_[k] = A[k] + t * (B[k] - A[k]);
    hn_n_ = n;
    return hn_.data();
  }

  // Expected Welch values without level and noise, into m_.
  void model(double n, double v) {
    const std::size_t mf = bank_.fine_size();
    const std::complex<double>* H = responses_at(n);
    const double w0 = 2 * std::numbers::pi * bank_.fine_f(0);
    const double dw = 2 * std::numbers::pi * (bank_.fine_f(1) - bank_.fine_f(0));
    // Wheel phases e^{-iωτ_w} by recurrence along the fine grid, in plain real arithmetic
    // (std::complex products carry NaN/inf handling that costs several times the arithmetic).
    double pr[4], pi[4], rr[4], ri[4];
    for (int w = 0; w < 4; ++w) {
      const double tau = bank_.wheel_offset(w) / v;
      pr[w] = std::cos(-w0 * tau), pi[w] = std::sin(-w0 * tau);
      rr[w] = std::cos(-dw * tau), ri[w] = std::sin(-dw * tau);
    }
    const double oc2 = track::kOmegaC * track::kOmegaC, or2 = track::kOmegaR * track::kOmegaR;
    const double c_shape = 2 * std::numbers::pi / v * oc2;
    const double* h = reinterpret_cast<const double*>(H);  // (re, im) pairs, 4 wheels per fine point
    for (std::size_t j = 0; j < mf; ++j, h += 8) {
      double sr = 0, si = 0;
      for (int w = 0; w < 4; ++w) {
        const double hr = h[2 * w], hi = h[2 * w + 1];
        sr += hr * pr[w] - hi * pi[w];
        si += hr * pi[w] + hi * pr[w];
        const double npr = pr[w] * rr[w] - pi[w] * ri[w];
        pi[w] = pr[w] * ri[w] + pi[w] * rr[w];
        pr[w] = npr;
      }
      const double om = (w0 + dw * static_cast<double>(j)) / v;
      const double om2 = om * om;
      fine_[j] = (sr * sr + si * si) * c_shape / ((om2 + or2) * (om2 + oc2));
    }
    const auto& ker = bank_.kernel();
    const std::size_t taps = ker.size();
    for (std::size_t bb = 0; bb < m_.size(); ++bb) {
      const double* f = &fine_[bb * ModelBank::kFine];
      double acc = 0;
      for (std::size_t i = 0; i < taps; ++i) acc += ker[i] * f[i];
      m_[bb] = acc;
    }
  }

  // Expected Welch values for a cruise speed v, averaged over the ride's speed profile when the
  // spectrum is of the whole ride.
  void profile_model(double n, double v) {
    if (ride_s_ <= 0) return model(n, v);
    double ta = v / ramp_accel_, tc = ride_s_ - 2 * ta;
    double vc = v;
    if (tc < 0) {  // triangular: the peak speed follows from the duration
      ta = ride_s_ / 2;
      tc = 0;
      vc = std::min(v, ramp_accel_ * ta);
    }
    acc_.assign(m_.size(), 0.0);
    auto add = [&](double vv, double w) {
      model(n, std::max(vv, 1.0));
      for (std::size_t b = 0; b < m_.size(); ++b) acc_[b] += w * m_[b];
    };
    if (tc > 0) add(vc, tc / ride_s_);
    constexpr int kRamp = 6;
    for (int i = 0; i < kRamp; ++i) add(vc * (i + 0.5) / kRamp, 2 * ta / ride_s_ / kRamp);
    m_ = acc_;
  }

  // −ℓ with the level a profiled out (Newton in ln a).
  double eval(double n, double v, double* level = nullptr) {
    profile_model(n, v);
    double num = 0, den = 0;
    for (std::size_t b = 0; b < m_.size(); ++b) {
      num += std::max(p_[b] - n0_, 0.1 * p_[b]);
      den += m_[b];
    }
    double la = std::log(std::max(num / den, 1e-300));
    for (int it = 0; it < 8; ++it) {
      const double a = std::exp(la);
      double g = 0, h = 0;
      for (std::size_t b = 0; b < m_.size(); ++b) {
        const double c = a * m_[b], e = c + n0_, r = p_[b];
        g += c * (e - r) / (e * e);
        h += c * (e - r) / (e * e) + c * c / (e * e) - 2 * c * c * (e - r) / (e * e * e);
      }
      double step = h > 0 ? -g / h : -std::copysign(0.5, g);
      step = std::clamp(step, -2.0, 2.0);
      la += step;
      if (std::fabs(step) < 1e-5) break;  // 1e-5 in ln a: far below what moves −ℓ
    }
    const double a = std::exp(la);
    double nll = 0;
    for (std::size_t b = 0; b < m_.size(); ++b) {
      const double e = a * m_[b] + n0_;
      nll += std::log(e) + p_[b] / e;
    }
    nll *= k_;
    if (prior_) nll += 0.5 * (n - prior_->mean) * (n - prior_->mean) / (prior_->sd * prior_->sd);
    if (level) *level = a;
    return nll;
  }

  const std::vector<double>& m() const { return m_; }

 private:
  const ModelBank& bank_;
  double k_, n0_;
  std::optional<Prior> prior_;
  std::vector<double> p_, fine_, m_, acc_;
  std::vector<std::complex<double>> hn_;
  double hn_n_ = std::numeric_limits<double>::quiet_NaN();
  double ride_s_ = 0, ramp_accel_ = 0;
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

const PsdSummary& pick(const std::vector<PsdSummary>& ride) {
  if (ride.empty()) throw EstimateError("no summary to estimate from");
  const PsdSummary* best = &ride[0];
  for (const auto& s : ride)
    if (s.n_avg > best->n_avg || (s.n_avg == best->n_avg && s.final && !best->final)) best = &s;
  return *best;
}

}  // namespace

Estimator::Estimator(const CarClass& car, const EstimatorOptions& opt) : car_(car), opt_(opt) {
  if (car.model != VehicleModel::kHalfCar) throw EstimateError("car class '" + car.name + "' is not a half_car class");
}

std::shared_ptr<const ModelBank> Estimator::bank_for(const PsdSummary& s) const {
  if (s.n_avg == 0) throw EstimateError("summary has no Welch averages");
  const BankKey key = bank_key(car_, s, opt_);
  if (std::fabs(s.position_m) > car_.carbody_length_m / 2) throw EstimateError("sensor position is off the carbody");
  auto bank = get_model_bank(car_, key);
  if (bank->bin_lo() < s.first_bin || bank->bin_hi() >= s.first_bin + s.psd.size())
    throw EstimateError("summary spectrum does not cover the estimator band");
  return bank;
}

double Estimator::neg_log_likelihood(const PsdSummary& s, double n, double v, double* level) const {
  return whittle_neg_log_likelihood(*bank_for(s), s, n, v, opt_.noise_ug_per_rthz, level);
}

BankKey bank_key(const CarClass& car, const PsdSummary& s, const EstimatorOptions& opt) {
  BankKey key;
  key.car_class_json = car_class_to_json(car).dump();
  key.position_m = s.position_m;
  key.fs_hz = s.fs_hz;
  key.nperseg = s.nperseg;
  key.band_low_hz = opt.band_low_hz;
  key.band_high_hz = opt.band_high_hz;
  return key;
}

double whittle_neg_log_likelihood(const ModelBank& bank, const PsdSummary& s, double n, double v, double noise_ug, double* level) {
  if (bank.bin_lo() < s.first_bin || bank.bin_hi() >= s.first_bin + s.psd.size() || s.n_avg == 0)
    throw EstimateError("summary spectrum does not cover the estimator band");
  const double nd = noise_ug * 1e-6 * kStandardGravity;
  Fit fit(bank, s, nd * nd, std::nullopt);
  return fit.eval(n, v, level);
}

std::vector<double> Estimator::model_psd(const PsdSummary& s, double n, double v, double level) const {
  auto bank = bank_for(s);
  const double nd = opt_.noise_ug_per_rthz * 1e-6 * kStandardGravity;
  Fit fit(*bank, s, nd * nd, std::nullopt, opt_.ramp_accel_mps2);
  fit.profile_model(n, v);
  std::vector<double> out = fit.m();
  for (double& x : out) x = level * x + nd * nd;
  return out;
}

Estimate Estimator::estimate(const std::vector<PsdSummary>& ride, const std::optional<Prior>& prior) const {
  const PsdSummary& s = pick(ride);
  auto bank = bank_for(s);
  const double nd = opt_.noise_ug_per_rthz * 1e-6 * kStandardGravity;
  Fit fit(*bank, s, nd * nd, prior, opt_.ramp_accel_mps2);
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
    if (val < best) best = val, best_n = n, best_v = v;
  }

  // 3. Profile-likelihood interval in n (speed re-optimised locally at each n).
  auto profile = [&](double n) {
    double val;
    golden([&](double vv) { return fit.eval(n, vv); }, best_v * 0.998, best_v * 1.002, 10, &val);
    return val;
  };
  const double threshold = s.cruise_only ? opt_.interval_threshold : opt_.interval_threshold_whole_ride;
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
  e.speed_kmh = best_v * 3.6;
  fit.eval(best_n, best_v, &e.track_level);
  e.neg_log_likelihood = best;
  e.n_avg = s.n_avg;
  e.at_bound = best_n < 0.5 || best_n > nmax - 0.5;
  e.load_percent = load_percent(best_n, car_.seated_capacity, car_.standing_capacity);
  e.status = occupancy_status(best_n, car_.seated_capacity, car_.standing_capacity);
  return e;
}

}  // namespace paxsense::estimate
