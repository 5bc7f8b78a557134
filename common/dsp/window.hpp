#pragma once
// Spectral windows.

#include <cstddef>
#include <vector>

namespace paxsense::dsp {

// Periodic Hann window of length n, identical to scipy.signal.get_window('hann', n):
// w[i] = 0.5 - 0.5 cos(2π i / n). REQUIRES: n >= 1 (n == 1 gives {1}).
std::vector<double> hann_periodic(std::size_t n);

}  // namespace paxsense::dsp
