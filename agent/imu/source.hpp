#pragma once
// Where an agent's samples come from. One interface; the config's "source.type" picks the
// implementation (make_source). read() blocks until the next sample (paced in real time for
// live and real-time sources) and returns false at the end of input or after request_stop().
// Sample times are seconds on the source's own monotonic clock; utc_ms() maps them to UTC.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "agent/config.hpp"
#include "common/io/imu_sample.hpp"

namespace paxsense::agent {

class ImuSource {
 public:
  virtual ~ImuSource() = default;
  virtual bool read(ImuSample* out) = 0;
  virtual double fs_hz() const = 0;
  virtual std::string describe() const = 0;
  // UTC time in ms of source time t (s).
  virtual std::int64_t utc_ms(double t) const = 0;
  // Samples the source knows it lost (a live sensor's FIFO overrun); 0 for files and simulators.
  virtual std::uint64_t dropped_samples() const { return 0; }
  void request_stop() { stop_ = true; }

 protected:
  bool stopping() const { return stop_; }

 private:
  std::atomic<bool> stop_{false};
};

// Throws ConfigError / std::runtime_error when the source cannot be opened.
std::unique_ptr<ImuSource> make_source(const AgentConfig& cfg);

// UTC for live sources whose sample times are CLOCK_MONOTONIC seconds: t plus the offset of
// the wall clock from the monotonic clock, read again at each call. A Raspberry Pi has no
// real-time clock: it boots on fake-hwclock's last saved time, and the agent may start before
// NTP has set the clock (hours or days off). Rides are then timed by the clock as set from then
// on, not by the offset the agent started with. A move of the offset by more than a second (NTP
// steps the clock; it slews smaller errors) is logged once with its size. A ride's start and
// end are converted at the same moment (RideSummarizer), so its duration stays its own.
// Thread-safe.
class MonotonicUtc {
 public:
  // offset_ms: the wall clock minus the monotonic clock, in ms (the system's clocks; tests give
  // their own).
  explicit MonotonicUtc(std::function<std::int64_t()> offset_ms = {});
  std::int64_t utc_ms(double monotonic_t) const;

 private:
  std::function<std::int64_t()> read_;
  mutable std::atomic<std::int64_t> offset_ms_;
};

// Sleeps so that source time t is reached at wall time start + (t − t0)/scale; returns early
// (false) when stop becomes true. Shared by the paced sources.
class Pacer {
 public:
  explicit Pacer(double time_scale) : scale_(time_scale) {}
  bool wait_until(double t, const std::atomic<bool>* stop = nullptr);

 private:
  double scale_;
  bool started_ = false;
  double t0_ = 0, wall0_ = 0;
};

}  // namespace paxsense::agent
