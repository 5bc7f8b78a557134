#include "common/dsp/fftw_planner.hpp"

namespace paxsense::dsp {

std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace paxsense::dsp
