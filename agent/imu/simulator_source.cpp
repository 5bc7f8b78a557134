#include "agent/imu/simulator_source.hpp"

#include <cmath>
#include <cstdio>

#include "common/sim/line.hpp"
#include "common/util/time.hpp"
#include "common/vehicle/car_class.hpp"

namespace paxsense::agent {

SimulatorSource::SimulatorSource(const AgentConfig& cfg)
    : fs_(cfg.fs_hz), src_(cfg.source), pacer_(cfg.source.time_scale), utc0_ms_(utc_now_ms()) {
  const CarClass car = resolve_car_class(src_.car_class);
  const sim::Line line = sim::random_line(src_.seed, std::min(src_.rides, 100000), car.rated_capacity());
  sim::SimOptions o;
  o.fs_hz = fs_;
  o.sensor_x_m = cfg.position_m;
  o.seed = src_.seed * 7919 + 17;
  o.imu.accel_noise_ug_per_rthz = src_.noise_ug_per_rthz;
  sim_ = std::make_unique<sim::LineSimulator>(car, line, o);
}

bool SimulatorSource::read(ImuSample* out) {
  if (stopping() || !sim_->next(out)) return false;
  if (src_.realtime && !pacer_.wait_until(out->time_s)) return false;
  return true;
}

std::string SimulatorSource::describe() const {
  char scale[32];
  std::snprintf(scale, sizeof scale, "real time x%g", src_.time_scale);  // "x10", "x0.5"
  return "simulator (seed " + std::to_string(src_.seed) + ", " + std::to_string(sim_->truth().size()) + " rides, " +
         (src_.realtime ? std::string(scale) : std::string("as fast as possible")) + ")";
}

std::int64_t SimulatorSource::utc_ms(double t) const {
  // Simulated seconds stay seconds: ride durations are physical data (the estimator models a
  // whole ride's speed profile from its duration). With time_scale ≠ 1 the summaries' times
  // therefore run ahead of (or behind) the wall clock.
  return utc0_ms_ + static_cast<std::int64_t>(std::llround(t * 1000.0));
}

}  // namespace paxsense::agent
