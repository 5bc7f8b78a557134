#include "common/estimate/search_terms.hpp"

#include "common/dsp/welch_correlation.hpp"
#include "common/estimate/whittle_inflation.hpp"

namespace paxsense::estimate::detail {

Inflation load_variance_inflation(const double* e, double* d_load, double* d_speed, std::size_t nb, double dn, double n0, const PsdSummary& s,
                                  double* work) {
  double* ga = work;
  for (std::size_t k = 0; k < nb; ++k) d_load[k] /= dn * e[k], d_speed[k] /= e[k], ga[k] = 1.0 - n0 / e[k];
  const double* nuisance[2] = {d_speed, ga};
  const auto c = dsp::hann_welch_bin_covariance(s.nperseg, s.n_avg);
  double rr = 0;
  Inflation out;
  out.f = whittle_variance_inflation(d_load, nuisance, 2, nb, c.data(), c.size(), work + nb, &rr);
  out.information = static_cast<double>(s.n_avg) * rr;
  return out;
}

}  // namespace paxsense::estimate::detail
