#include "common/dsp/window.hpp"

#include <cmath>
#include <numbers>

namespace paxsense::dsp {

std::vector<double> hann_periodic(std::size_t n) {
  std::vector<double> w(n, 1.0);
  if (n <= 1) return w;
  for (std::size_t i = 0; i < n; ++i)
    w[i] = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(n));
  return w;
}

}  // namespace paxsense::dsp
