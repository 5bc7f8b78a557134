#include "agent/imu/source.hpp"

#include <chrono>
#include <cmath>
#include <thread>

#include "agent/imu/iio_source.hpp"
#include "agent/imu/lsm9ds1_source.hpp"
#include "agent/imu/replay_source.hpp"
#include "agent/imu/simulator_source.hpp"
#include "common/util/time.hpp"

namespace paxsense::agent {

std::unique_ptr<ImuSource> make_source(const AgentConfig& cfg) {
  if (cfg.source.type == "simulator") return std::make_unique<SimulatorSource>(cfg);
  if (cfg.source.type == "replay") return std::make_unique<ReplaySource>(cfg);
  if (cfg.source.type == "lsm9ds1") return std::make_unique<Lsm9ds1Source>(cfg);
  if (cfg.source.type == "iio") return std::make_unique<IioSource>(cfg);
  throw ConfigError("source type '" + cfg.source.type + "' is not available");
}

MonotonicUtc::MonotonicUtc() : offset_ms_(utc_now_ms() - static_cast<std::int64_t>(std::llround(monotonic_s() * 1000.0))) {}

std::int64_t MonotonicUtc::utc_ms(double t) const { return offset_ms_ + static_cast<std::int64_t>(std::llround(t * 1000.0)); }

bool Pacer::wait_until(double t, const std::atomic<bool>* stop) {
  const double now = monotonic_s();
  if (!started_) {
    started_ = true;
    t0_ = t;
    wall0_ = now;
    return true;
  }
  double due = wall0_ + (t - t0_) / scale_;
  // Sleep in slices of at most 100 ms so a stop request is seen quickly.
  while (due - monotonic_s() > 0.002) {
    if (stop && *stop) return false;
    const double dt = std::min(0.1, due - monotonic_s());
    if (dt > 0) std::this_thread::sleep_for(std::chrono::duration<double>(dt));
  }
  return true;
}

}  // namespace paxsense::agent
