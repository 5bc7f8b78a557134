// The bounds each benchmark ride's error is compared with, all at the ride's true load and speed
// under the true car's model (`truth`), the level fitted there.
#pragma once

#include <memory>
#include <vector>

#include "common/estimate/estimator.hpp"
#include "common/estimate/model_bank.hpp"
#include "common/summary/summary.hpp"

namespace paxsense::bench {

struct Bounds {
  // The Cramér–Rao sd of n from the expected Fisher information of the Whittle likelihood in
  // (n, V, ln a): I = K Σ_k ∇E_k ∇E_kᵀ / E_k² (the tables' CRB).
  double crb = 0;
  // The sd the Whittle fit itself can reach from a Welch average, whose neighbouring bins are
  // correlated: crb · √F (estimate/whittle_inflation.hpp, dsp/welch_correlation.hpp; SB).
  double sandwich = 0;
  // The bound itself with that correlation, from the information K·Gᵀ C⁻¹ G of the bins taken as
  // Gaussian with covariance E_k E_l c_|k−l| / K (G: the gradients of ln E in n, V and ln a; C: the
  // Welch bins' correlation for a smooth spectrum), which no unbiased estimator from the summary
  // beats — the Whittle fit included, whatever search finds its optimum (to the extent the bins
  // are Gaussian: they are χ²-like; CB).
  double correlated = 0;
  // The same bound with the covariance of the model's own spectrum (dsp::hann_welch_covariance_of),
  // whose wheel-delay comb makes neighbouring bins correlate otherwise than a smooth spectrum's;
  // for a whole-ride spectrum, the covariance of its cruise spectrum (an approximation: the
  // ramps' spectra are smoother; CBm).
  double model = 0;
  // The Whittle fit's own asymptotic sd under that covariance, the sandwich J⁻¹VJ⁻¹ with J = K·GᵀG
  // and V = K·GᵀMG (M that covariance): what the fit, which weighs every bin alike, loses against
  // the bound, which weighs them by M⁻¹ (SBm).
  double whittle_model = 0;
};

Bounds ride_bounds(const estimate::Estimator& truth, const PsdSummary& s, double n, double v);

// The model's PSD at (n, V, level a) with the noise floor, on its bank's fine grid (frequencies into
// *f): the spectrum before the Hann window's smoothing, for the Welch bins' covariance and draws.
std::shared_ptr<const estimate::ModelBank> fine_model_psd(const estimate::Estimator& est, const PsdSummary& s, double n, double v, double a,
                                                         std::vector<double>* f, std::vector<double>* p);

}  // namespace paxsense::bench
