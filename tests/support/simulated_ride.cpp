#include "support/simulated_ride.hpp"

#include <catch2/catch.hpp>

#include "common/sim/line_simulator.hpp"
#include "common/summary/codec.hpp"
#include "common/summary/ride_summarizer.hpp"

namespace paxsense::testing {

PsdSummary simulated_ride_summary(const CarClass& car, const sim::Segment& segment, double x_m, std::uint64_t seed, double dwell_s,
                                  double accel_mps2) {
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
  std::vector<PsdSummary> out;
  RideSummarizer rs(so, [&](const RideOutput& r) { out.push_back(r.summary); });
  ImuSample x;
  while (s.next(&x)) rs.push(x);
  rs.finish();
  REQUIRE(out.size() == 1);
  return decode_summary(encode_summary(out[0]));
}

}  // namespace paxsense::testing
