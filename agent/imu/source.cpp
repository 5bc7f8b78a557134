#include "agent/imu/source.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "agent/imu/iio_source.hpp"
#include "agent/imu/lsm9ds1_source.hpp"
#include "agent/imu/replay_source.hpp"
#include "agent/imu/simulator_source.hpp"
#include "common/util/log_line.hpp"
#include "common/util/time.hpp"

namespace paxsense::agent {

std::unique_ptr<ImuSource> make_source(const AgentConfig& cfg) {
  if (cfg.source.type == "simulator") return std::make_unique<SimulatorSource>(cfg);
  if (cfg.source.type == "replay") return std::make_unique<ReplaySource>(cfg);
  if (cfg.source.type == "lsm9ds1") return std::make_unique<Lsm9ds1Source>(cfg);
  if (cfg.source.type == "iio") return std::make_unique<IioSource>(cfg);
  throw ConfigError("source type '" + cfg.source.type + "' is not available");
}

namespace {
std::int64_t wall_minus_monotonic_ms() { return utc_now_ms() - static_cast<std::int64_t>(std::llround(monotonic_s() * 1000.0)); }
}  // namespace

MonotonicUtc::MonotonicUtc(std::function<std::int64_t()> offset_ms)
    : read_(offset_ms ? std::move(offset_ms) : std::function<std::int64_t()>(wall_minus_monotonic_ms)), offset_ms_(read_()) {}

std::int64_t MonotonicUtc::utc_ms(double t) const {
  const std::int64_t now = read_();
  const std::int64_t was = offset_ms_.exchange(now);
  if (std::llabs(now - was) > 1000) {
    char by[32];
    std::snprintf(by, sizeof by, "%+.1f", static_cast<double>(now - was) / 1000.0);
    LogLine() << "paxsense-agent: the wall clock moved by " << by << " s (NTP, or a clock set after boot); rides are timed by it from now on";
  }
  return now + static_cast<std::int64_t>(std::llround(t * 1000.0));
}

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
