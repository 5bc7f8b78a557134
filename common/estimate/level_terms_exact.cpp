// level_terms_d: the double likelihood kernel (level_terms.hpp): the per-bin work in double
// lanes (lanes.hpp); one exponential and one logarithm per call.
#include <cmath>

#include "common/estimate/lanes.hpp"
#include "common/estimate/level_terms.hpp"

namespace paxsense::estimate {

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
LevelTerms level_terms_d(const float* x, const double* p, std::size_t nb, std::size_t ns, double log_a, double n0, double sum_ln_m) {
  const auto s = level_sums<double>(x, p, ns, std::exp(log_a), n0);
  const double lu = std::log(s.prod) + static_cast<double>(s.exp2) * std::numbers::ln2;
  return {static_cast<double>(nb) * log_a - lu + sum_ln_m + s.w, s.g - static_cast<double>(ns - nb), s.h};
}

}  // namespace paxsense::estimate
