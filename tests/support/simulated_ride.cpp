#include "support/simulated_ride.hpp"

#include <catch2/catch.hpp>

#include "common/sim/line_simulator.hpp"
#include "common/summary/codec.hpp"
#include "common/summary/ride_summarizer.hpp"

namespace paxsense::testing {

namespace {
std::vector<PsdSummary> simulate(const CarClass& car, const sim::Segment& segment, double x_m, std::uint64_t seed, double dwell_s, double accel_mps2,
                                 double interim_s) {
  sim::Line line;
  line.dwell_s = dwell_s;
  line.accel_mps2 = accel_mps2;
  line.segments.push_back(segment);
  sim::SimOptions o;
  o.sensor_x_m = x_m;
  o.seed = seed;
  sim::LineSimulator s(car, line, o);
  SummarizerOptions so;
  so.position_m = x_m;
  so.epoch_ms = 1796000000000;
  so.interim_every_s = interim_s;
  std::vector<PsdSummary> out;
  RideSummarizer rs(so, [&](const RideOutput& r) { out.push_back(decode_summary(encode_summary(r.summary))); });
  ImuSample x;
  while (s.next(&x)) rs.push(x);
  rs.finish();
  return out;
}
}  // namespace

PsdSummary simulated_ride_summary(const CarClass& car, const sim::Segment& segment, double x_m, std::uint64_t seed, double dwell_s,
                                  double accel_mps2) {
  const auto out = simulate(car, segment, x_m, seed, dwell_s, accel_mps2, 0);
  REQUIRE(out.size() == 1);
  return out[0];
}

std::vector<PsdSummary> simulated_ride_summaries(const CarClass& car, const sim::Segment& segment, double x_m, std::uint64_t seed, double interim_s) {
  auto out = simulate(car, segment, x_m, seed, 15, 1.0, interim_s);
  REQUIRE(!out.empty());
  REQUIRE(out.back().final);
  return out;
}

}  // namespace paxsense::testing
