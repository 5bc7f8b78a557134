#pragma once
// The CLI's view of the on-car pipeline: a log's rides as decoded wire summaries (exactly what
// the server would store), shared by `estimate` and `calibrate`.

#include <string>
#include <vector>

#include "common/summary/ride_summarizer.hpp"

namespace paxsense::cli {

// Runs the summarizer over samples; returns each ride's final summary after a wire round trip.
std::vector<RideOutput> ride_summaries(const std::vector<ImuSample>& samples, double position_m, std::size_t nperseg);

}  // namespace paxsense::cli
