#include "common/dsp/segmenter.hpp"

#include <catch2/catch.hpp>
#include <cmath>

#include "common/sim/line.hpp"
#include "common/sim/line_simulator.hpp"
#include "common/vehicle/car_class.hpp"

using namespace paxsense;

namespace {
struct Found {
  double start, end;
};

std::vector<Found> segment(sim::LineSimulator& s) {
  dsp::RideSegmenter seg;
  std::vector<Found> out;
  auto on = [&](const std::optional<dsp::RideEvent>& e) {
    if (e && e->kind == dsp::RideEvent::Kind::kEnd && !e->too_short) out.push_back({e->start_s, e->end_s});
  };
  ImuSample x;
  while (s.next(&x)) on(seg.push(x));
  on(seg.finish());
  return out;
}
}  // namespace

TEST_CASE("segmenter finds every ride of simulated multi-stop runs within 2 s", "[segmenter]") {
  const CarClass steel = builtin_car_class("metro-zhou2009");
  const CarClass air = builtin_car_class("metro-zhou2009-air");
  int rides = 0;
  double worst = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const sim::Line line = sim::random_line(seed, 6, steel.rated_capacity());
    sim::SimOptions o;
    o.seed = seed;
    o.sensor_x_m = seed % 2 ? 0.0 : steel.bogie_half_distance_m;
    sim::LineSimulator s(seed % 3 ? steel : air, line, o);
    const auto found = segment(s);
    const auto& truth = s.truth();
    INFO("seed " << seed);
    REQUIRE(found.size() == truth.size());  // none split, none merged, none invented
    for (std::size_t i = 0; i < truth.size(); ++i) {
      INFO("ride " << i << " truth " << truth[i].start_s << "-" << truth[i].end_s << " found " << found[i].start << "-" << found[i].end);
      CHECK(std::fabs(found[i].start - truth[i].start_s) <= 2.0);
      CHECK(std::fabs(found[i].end - truth[i].end_s) <= 2.0);
      worst = std::max({worst, std::fabs(found[i].start - truth[i].start_s), std::fabs(found[i].end - truth[i].end_s)});
      ++rides;
    }
  }
  WARN("segmented " << rides << " rides, worst boundary error " << worst << " s");
}

TEST_CASE("a stopped car with door slams and people walking starts no ride", "[segmenter]") {
  const CarClass car = builtin_car_class("metro-zhou2009");
  // A 20 m ride between two long, busy dwells: only that ride may be found.
  sim::Line line;
  line.dwell_s = 240;
  line.segments.push_back({400, 4, 9, 30, 150});
  sim::SimOptions o;
  sim::LineSimulator s(car, line, o);
  const auto found = segment(s);
  REQUIRE(found.size() == 1);
  CHECK(std::fabs(found[0].start - s.truth()[0].start_s) <= 2.0);
}

TEST_CASE("segmenter drops rides shorter than min_ride_s", "[segmenter]") {
  dsp::RideSegmenter seg;
  ImuSample x;
  int ends = 0, short_ends = 0;
  for (int i = 0; i < 100 * 60; ++i) {
    x.time_s = i * 0.01;
    // 4 s of traction, 3 s of braking: a shunting move, not a ride.
    const bool traction = x.time_s > 20 && x.time_s < 24, braking = x.time_s >= 24 && x.time_s < 27;
    x.accel_g[0] = traction ? 0.1 : braking ? -0.1 : 0.0;
    x.accel_g[2] = 1.0;
    if (auto e = seg.push(x); e && e->kind == dsp::RideEvent::Kind::kEnd) {
      ++ends;
      short_ends += e->too_short;
    }
  }
  CHECK(ends == 1);
  CHECK(short_ends == 1);
}

TEST_CASE("without braking a quiet spell is a smooth cruise, not a stop", "[segmenter]") {
  dsp::RideSegmenter seg;
  ImuSample x;
  int ends = 0;
  for (int i = 0; i < 100 * 200; ++i) {
    x.time_s = i * 0.01;
    x.accel_g[0] = (x.time_s > 20 && x.time_s < 35) ? 0.1 : 0.0;  // traction, then 165 s of calm cruise
    x.accel_g[2] = 1.0;
    if (auto e = seg.push(x); e && e->kind == dsp::RideEvent::Kind::kEnd) ++ends;
  }
  CHECK(ends == 0);
  CHECK(seg.moving());
}
