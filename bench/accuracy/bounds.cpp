#include "accuracy/bounds.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

#include "common/dsp/welch_correlation.hpp"
#include "common/io/imu_sample.hpp"
#include "common/estimate/welch_model.hpp"
#include "common/estimate/whittle_inflation.hpp"

namespace paxsense::bench {

std::shared_ptr<const estimate::ModelBank> fine_model_psd(const estimate::Estimator& est, const PsdSummary& s, double n, double v, double a,
                                                         std::vector<double>* f, std::vector<double>* p) {
  auto bank = estimate::get_model_bank(est.car(), estimate::bank_key(est.car(), s, est.options()));  // the estimator's own, cached
  estimate::WelchModel wm(*bank);
  wm.at(n, v);
  const double nd = est.options().noise_ug_per_rthz * 1e-6 * kStandardGravity;
  f->resize(bank->fine_size()), p->resize(bank->fine_size());
  for (std::size_t j = 0; j < f->size(); ++j) (*f)[j] = bank->fine_f(j), (*p)[j] = a * wm.fine()[j] + nd * nd;
  return bank;
}

Bounds ride_bounds(const estimate::Estimator& truth, const PsdSummary& s, double n, double v) {
  Bounds b;
  double a = 0;
  truth.neg_log_likelihood(s, n, v, &a);
  auto E = [&](double nn, double vv, double la) { return truth.model_psd(s, nn, vv, std::exp(la)); };
  const double la = std::log(a);
  const auto e0 = E(n, v, la);
  const double hn = 0.5, hv = v * 1e-4, ha = 1e-3;
  const auto en1 = E(std::max(0.0, n - hn), v, la), en2 = E(n + hn, v, la);
  const double dn = n + hn - std::max(0.0, n - hn);
  const auto ev1 = E(n, v - hv, la), ev2 = E(n, v + hv, la);
  const auto ea1 = E(n, v, la - ha), ea2 = E(n, v, la + ha);
  double I[3][3] = {};
  std::vector<double> gn(e0.size());
  std::vector<std::vector<double>> nuisance(2, std::vector<double>(e0.size()));
  for (std::size_t k = 0; k < e0.size(); ++k) {
    const double g[3] = {(en2[k] - en1[k]) / dn, (ev2[k] - ev1[k]) / (2 * hv), (ea2[k] - ea1[k]) / (2 * ha)};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) I[i][j] += s.n_avg * g[i] * g[j] / (e0[k] * e0[k]);
    gn[k] = g[0] / e0[k], nuisance[0][k] = g[1] / e0[k], nuisance[1][k] = g[2] / e0[k];
  }
  const auto c = dsp::hann_welch_bin_covariance(s.nperseg, s.n_avg);
  const double inflation = estimate::whittle_variance_inflation(gn, nuisance, c);
  {
    const auto nb = static_cast<Eigen::Index>(gn.size());
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(nb, nb), G(nb, 3);
    for (Eigen::Index k = 0; k < nb; ++k) {
      for (std::size_t d = 0; d < c.size() && k + static_cast<Eigen::Index>(d) < nb; ++d)
        C(k, k + static_cast<Eigen::Index>(d)) = C(k + static_cast<Eigen::Index>(d), k) = c[d];
      G(k, 0) = gn[static_cast<std::size_t>(k)], G(k, 1) = nuisance[0][static_cast<std::size_t>(k)], G(k, 2) = nuisance[1][static_cast<std::size_t>(k)];
    }
    const Eigen::Matrix3d info = static_cast<double>(s.n_avg) * (G.transpose() * C.ldlt().solve(G));
    b.correlated = std::sqrt(std::max(0.0, info.inverse()(0, 0)));
    std::vector<double> f, p;
    const auto bank = fine_model_psd(truth, s, n, v, a, &f, &p);
    const auto cm = dsp::hann_welch_covariance_of(f, p, s.fs_hz, s.nperseg, bank->bin_lo(), static_cast<std::size_t>(nb), s.n_avg);
    const Eigen::Map<const Eigen::MatrixXd> M(cm.matrix.data(), nb, nb);  // symmetric: row- or column-major alike
    const Eigen::Matrix3d info_m = static_cast<double>(s.n_avg) * (G.transpose() * M.ldlt().solve(G));
    b.model = std::sqrt(std::max(0.0, info_m.inverse()(0, 0)));
    const Eigen::Matrix3d J = G.transpose() * G, Ji = J.inverse(), V = G.transpose() * M * G;
    b.whittle_model = std::sqrt(std::max(0.0, (Ji * V * Ji)(0, 0) / static_cast<double>(s.n_avg)));
  }
  // [I⁻¹]_00 by cofactors.
  const double det = I[0][0] * (I[1][1] * I[2][2] - I[1][2] * I[2][1]) - I[0][1] * (I[1][0] * I[2][2] - I[1][2] * I[2][0]) +
                     I[0][2] * (I[1][0] * I[2][1] - I[1][1] * I[2][0]);
  const double c00 = I[1][1] * I[2][2] - I[1][2] * I[2][1];
  b.crb = std::sqrt(std::max(0.0, c00 / det));
  b.sandwich = b.crb * std::sqrt(inflation);
  return b;
}

}  // namespace paxsense::bench
