#pragma once
// What the estimator's two searches (estimator_exact.cpp, table_search.hpp) share: the load
// prior's term, the level prior, the saturated model of a fit's deviance, the widening of an interval to other speed modes, and the Whittle
// fit's variance inflation for the load. Internal to common/estimate; not an interface for callers.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include "common/estimate/estimator.hpp"

namespace paxsense::estimate::detail {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

inline double prior_term(const Prior& p, double n) { return 0.5 * (n - p.mean) * (n - p.mean) / (p.sd * p.sd); }

// −ℓ of the saturated model E = P over nb band values p with K Welch averages: K·Σ (ln P + 1).
// A fit's deviance is 2 (its −ℓ without priors − this): K·Σ 2(P/E − ln(P/E) − 1), about nb when
// the model holds (Estimate::deviance_per_bin). Both searches use it (the table search on its
// float spectrum, the exact one on its double one).
template <class T>
double saturated_neg_log_likelihood(const T* p, std::size_t nb, double k) {
  double sum = 0;
  for (std::size_t b = 0; b < nb; ++b) sum += std::log(std::max(static_cast<double>(p[b]), 1e-300)) + 1;
  return k * sum;
}

// A likelihood with more than one speed mode (a short ride's whole-ride spectrum can fit two
// speeds about equally): the interval is where the profile over speed stays below `level`, so it
// takes in the load of every other mode found below it (modes: the search's candidates, (−ℓ, n)).
inline void widen_to_modes(const std::vector<std::pair<double, double>>& modes, double level, Estimate* e) {
  for (const auto& [val, n] : modes)
    if (val <= level) e->passengers_low = std::min(e->passengers_low, n), e->passengers_high = std::max(e->passengers_high, n);
}

// The same likelihood's point estimate: the estimate's load averaged with the other modes' (those
// more than kSameModeWithin passengers from it), each weighted by its likelihood relative to the
// estimate's, exp(−(−ℓ_m − nll)/F): the Whittle likelihood's log-ratios tempered by its variance
// inflation F (they overstate the data's by about F), a discrete stand-in for the load's mean
// over the speed. Kept within the interval. Where the other modes lie far behind (spectra of many
// Welch averages) it changes nothing; on a ride's first interim summary, two averages whose
// likelihood is nearly flat across speeds, it took estimator_accuracy's MAE from 13.35 to 12.54
// passengers (EstimatorOptions::average_speed_modes, docs/accuracy.md).
inline constexpr double kSameModeWithin = 3.0;
inline void average_over_modes(const std::vector<std::pair<double, double>>& modes, double nll, double inflation_f, Estimate* e) {
  double weight = 1, sum = e->passengers;
  for (const auto& [val, n] : modes) {
    if (std::fabs(n - e->passengers) < kSameModeWithin) continue;
    const double w = std::exp(-(val - nll) / std::max(inflation_f, 1.0));
    weight += w, sum += w * n;
  }
  e->passengers = std::clamp(sum / weight, e->passengers_low, e->passengers_high);
}

// The Whittle fit's variance inflation (whittle_inflation.hpp) for the load, from the model's
// expected PSD e at the fit (nb bins), the differences of E across loads dn apart (d_load) and
// across neighbouring speeds (d_speed): g = ∂ln E/∂n = d_load/(dn·e), nuisances the speed's
// (d_speed/e) and the level's (a m/E = 1 − N0/E); with the Whittle information K·g⊥ᵀg⊥ per
// passenger². d_load and d_speed become the gradients in place; work holds 4·nb doubles. Both
// searches use it (the table search on its rows, the exact one on model evaluations).
struct Inflation {
  double f = 1;            // F
  double information = 0;  // K · g⊥ᵀg⊥, per passenger² (0: unknown)
};
Inflation load_variance_inflation(const double* e, double* d_load, double* d_speed, std::size_t nb, double dn, double n0, const PsdSummary& s,
                                  double* work);

// The track-level prior's part of the objective in ln a: 0.5 (ln a − μ)²/σ², with gradient
// and curvature; nothing without a prior.
struct LevelPrior {
  double mu = 0, iv = 0;  // iv = 1/σ² (0: no prior)
  explicit LevelPrior(const std::optional<TrackPrior>& t) {
    if (t) mu = t->log_level_mean, iv = 1.0 / (t->log_level_sd * t->log_level_sd);
  }
  double value(double la) const { return 0.5 * iv * (la - mu) * (la - mu); }
  double grad(double la) const { return iv * (la - mu); }
};

}  // namespace paxsense::estimate::detail
