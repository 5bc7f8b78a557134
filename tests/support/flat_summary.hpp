#pragma once
// Test support: a valid summary with a flat spectrum, for tests of storage and transport that
// do not look at the spectrum itself.

#include <cstdint>
#include <string>

#include "common/summary/summary.hpp"

namespace paxsense::testing {

// Ride `seq` of a device: starts at 1796000000000 + seq·100 s, lasts 60 s, 100 Hz, nperseg 1024,
// 10 averages, bins 4…307 at `level` (m/s²)²/Hz.
PsdSummary flat_summary(const std::string& device_id, const std::string& car_id, std::uint64_t seq, double level = 1e-4);
// Its wire bytes.
std::string flat_summary_wire(const std::string& device_id, const std::string& car_id, std::uint64_t seq, double level = 1e-4);

}  // namespace paxsense::testing
