#pragma once
// FFTW's planner (plan creation and destruction) is not thread-safe; plan execution is.
// Every paxsense call into the planner holds this process-wide mutex.

#include <mutex>

namespace paxsense::dsp {

std::mutex& fftw_planner_mutex();

}  // namespace paxsense::dsp
