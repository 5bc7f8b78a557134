#include "common/estimate/estimator.hpp"

#include <catch2/catch.hpp>
#include <cmath>

#include "support/simulated_ride.hpp"

using namespace paxsense;
using estimate::OccupancyStatus;

namespace {
PsdSummary ride_summary(const CarClass& car, int passengers, double kmh, int track_class, double x_m, std::uint64_t seed) {
  return testing::simulated_ride_summary(car, {1800, track_class, seed, kmh, passengers}, x_m, seed + 100);
}
}  // namespace

TEST_CASE("occupancy thresholds on seated and standing capacity", "[estimate]") {
  // 50 seated, 150 standing.
  CHECK(estimate::occupancy_status(1, 50, 150) == OccupancyStatus::kEmpty);
  CHECK(estimate::occupancy_status(10, 50, 150) == OccupancyStatus::kManySeatsAvailable);
  CHECK(estimate::occupancy_status(30, 50, 150) == OccupancyStatus::kFewSeatsAvailable);
  CHECK(estimate::occupancy_status(80, 50, 150) == OccupancyStatus::kStandingRoomOnly);
  CHECK(estimate::occupancy_status(160, 50, 150) == OccupancyStatus::kCrushedStandingRoomOnly);
  CHECK(estimate::occupancy_status(200, 50, 150) == OccupancyStatus::kFull);
  CHECK(estimate::load_percent(100, 50, 150) == Approx(50));
  CHECK(std::string(estimate::to_string(OccupancyStatus::kFull)) == "FULL");
}

TEST_CASE("estimator recovers the load of simulated rides, speed unknown", "[estimate]") {
  const CarClass car = builtin_car_class("metro-zhou2009");
  const estimate::Estimator est(car);
  struct Case {
    int n;
    double kmh;
    int track;
    double x;
  };
  for (const Case c : {Case{0, 50, 4, 0.0}, Case{45, 70, 5, 0.0}, Case{120, 40, 3, 0.0}, Case{220, 60, 4, 0.0}, Case{90, 55, 4, 8.75}}) {
    const PsdSummary s = ride_summary(car, c.n, c.kmh, c.track, c.x, static_cast<std::uint64_t>(c.n + 7));
    const auto e = est.estimate(s);
    INFO("truth " << c.n << " at " << c.kmh << " km/h class " << c.track << " x " << c.x << ": " << e.passengers << " ["
                  << e.passengers_low << ", " << e.passengers_high << "] at " << e.speed_kmh << " km/h, K=" << e.n_avg);
    CHECK(std::fabs(e.passengers - c.n) <= 8);
    CHECK(e.passengers_low <= e.passengers);
    CHECK(e.passengers_high >= e.passengers);
    CHECK(e.passengers_low - 4 <= c.n);
    CHECK(e.passengers_high + 4 >= c.n);
    CHECK(e.speed_kmh == Approx(c.kmh).margin(1.0));
    CHECK(s.cruise_only);
  }
}

TEST_CASE("air-spring car: estimated from the bending mode", "[estimate]") {
  const CarClass car = builtin_car_class("metro-zhou2009-air");
  const estimate::Estimator est(car);
  const auto e = est.estimate(ride_summary(car, 150, 60, 4, 0.0, 5));
  CHECK(std::fabs(e.passengers - 150) <= 10);
}

TEST_CASE("estimator refuses what it cannot use", "[estimate]") {
  CHECK_THROWS_AS(estimate::Estimator(builtin_car_class("two-dof-report")), estimate::EstimateError);
  const estimate::Estimator est(builtin_car_class("metro-zhou2009"));
  PsdSummary s;
  s.fs_hz = 100;
  s.nperseg = 1024;
  s.first_bin = 4;
  s.psd.assign(304, 1e-4);
  s.n_avg = 0;
  CHECK_THROWS_AS(est.estimate(s), estimate::EstimateError);
  s.n_avg = 10;
  s.psd.assign(50, 1e-4);  // band ends at 5 Hz
  CHECK_THROWS_AS(est.estimate(s), estimate::EstimateError);
  CHECK_THROWS_AS(est.estimate(std::vector<PsdSummary>{}), estimate::EstimateError);
}
