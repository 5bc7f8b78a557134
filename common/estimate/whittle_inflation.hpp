#pragma once
// By how much a Whittle fit's variance exceeds its own Cramér–Rao bound when the PSD's bins are
// correlated, as a Welch average's are (dsp/welch_correlation.hpp).
//
// The Whittle likelihood K Σ_k [ln E_k + P_k/E_k] takes Var(P_k) = E_k²/K and the bins as
// independent; its Fisher information for a parameter θ, with nuisances profiled out, is
// K · g⊥ᵀg⊥, where g_k = ∂ln E_k/∂θ and g⊥ is g less its least-squares projection on the
// nuisances' gradients. Its estimate's actual variance (the sandwich H⁻¹JH⁻¹) is
// Σ_{k,l} g⊥_k g⊥_l c[|k − l|] / (K (g⊥ᵀg⊥)²), so the ratio of the two is
//   F = Σ_{k,l} g⊥_k g⊥_l c[|k − l|] / g⊥ᵀg⊥      (c[d] = 0 beyond c's end).
// F = 1 for independent bins with χ²_{2K} scatter; for a Hann Welch average with 50 % overlap
// about 2 when g⊥ is smooth across neighbouring bins (c[1] ≈ 0.48), less when it changes sign
// from bin to bin.

#include <cstddef>
#include <vector>

namespace paxsense::estimate {

// F as above. g: ∂ln E_k/∂θ per bin; nuisance: the same per nuisance (any number, each g.size()
// long); c: n_avg-normalised bin covariance by lag. Returns 1 when g⊥ vanishes (no information:
// nothing to inflate). Nuisance gradients that are linearly dependent are skipped.
double whittle_variance_inflation(const std::vector<double>& g, const std::vector<std::vector<double>>& nuisance,
                                  const std::vector<double>& c);
// The same on raw arrays, for the estimator's hot path: g and nuisance[0..m) of nb bins each,
// c[0..nc); work holds (m + 1)·nb doubles (overwritten). No allocation. With residual, g⊥ᵀg⊥
// (the profiled Fisher information over K) goes there.
double whittle_variance_inflation(const double* g, const double* const* nuisance, std::size_t m, std::size_t nb, const double* c,
                                  std::size_t nc, double* work, double* residual = nullptr);

}  // namespace paxsense::estimate
