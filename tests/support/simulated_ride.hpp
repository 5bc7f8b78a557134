#pragma once
// Test support: one simulated ride of a car, through the agent's pipeline and the wire codec,
// as the server would decode it. Shared by the estimator and calibration tests.

#include <cstdint>
#include <vector>

#include "common/sim/line.hpp"
#include "common/summary/summary.hpp"
#include "common/vehicle/car_class.hpp"

namespace paxsense::testing {

// Simulates dwell, the ride `segment`, dwell, with the sensor at x_m and traction and braking at
// accel_mps2; REQUIREs exactly one ride and returns its decoded final summary.
PsdSummary simulated_ride_summary(const CarClass& car, const sim::Segment& segment, double x_m, std::uint64_t seed,
                                  double dwell_s = 15, double accel_mps2 = 1.0);
// The same ride's summaries with an interim summary every interim_s seconds as it goes (as an
// agent sends them), the final one last; each through the wire codec.
std::vector<PsdSummary> simulated_ride_summaries(const CarClass& car, const sim::Segment& segment, double x_m, std::uint64_t seed, double interim_s);
// An 1 800 m ride of `passengers` at kmh on FRA class track_class, its track drawn from seed and
// the simulation's noise from seed + 100, the sensor at x_m (simulated_ride_summary).
inline PsdSummary ride_summary(const CarClass& car, int passengers, double kmh, int track_class, double x_m, std::uint64_t seed) {
  return simulated_ride_summary(car, {1800, track_class, seed, kmh, passengers}, x_m, seed + 100);
}

}  // namespace paxsense::testing
