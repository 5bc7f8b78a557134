#include "common/estimate/welch_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "common/track/track_psd.hpp"

namespace paxsense::estimate {

WelchModel::WelchModel(const ModelBank& bank)
    : bank_(bank),
      fine_(bank.fine_size()),
      m_(bank.bin_hi() - bank.bin_lo() + 1),
      hn_n_(std::numeric_limits<double>::quiet_NaN()) {}

// The per-wheel responses interpolated at n, kept while n stays the same (speed scans evaluate
// many speeds at one load).
const std::complex<double>* WelchModel::responses_at(double n) {
  if (n == hn_n_) return hn_.data();
  const std::size_t mf = bank_.fine_size();
  const double u = std::clamp((n - bank_.n_lo()) / bank_.n_step(), 0.0, static_cast<double>(bank_.grid_size() - 1));
  const std::size_t g = std::min(static_cast<std::size_t>(u), bank_.grid_size() - 2);
  const double t = u - static_cast<double>(g);
  const std::complex<double>* A = bank_.grid_row(g);
  const std::complex<double>* B = bank_.grid_row(g + 1);
  hn_.resize(4 * mf);
  for (std::size_t k = 0; k < 4 * mf; ++k) hn_[k] = A[k] + t * (B[k] - A[k]);
  hn_n_ = n;
  return hn_.data();
}

const std::vector<double>& WelchModel::at(double n, double v) {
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
  return m_;
}

const std::vector<double>& WelchModel::ramp_mean(double n, double v) {
  acc_.assign(m_.size(), 0.0);
  for (int i = 0; i < kRampPoints; ++i) {
    at(n, std::max(v * (i + 0.5) / kRampPoints, 1.0));
    for (std::size_t b = 0; b < m_.size(); ++b) acc_[b] += m_[b] / kRampPoints;
  }
  m_ = acc_;
  return m_;
}

const std::vector<double>& WelchModel::over_ride(double n, double v, double ride_s, double ramp_accel, int ramps) {
  const RideProfile p = ride_profile(v, ride_s, ramp_accel, ramps);
  ramp_mean(n, p.peak_mps);
  if (p.cruise_share <= 0) return m_;
  ramp_ = m_;
  at(n, std::max(p.peak_mps, 1.0));
  for (std::size_t b = 0; b < m_.size(); ++b) m_[b] = p.cruise_share * m_[b] + p.ramp_share * ramp_[b];
  return m_;
}

}  // namespace paxsense::estimate
