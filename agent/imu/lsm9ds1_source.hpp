#pragma once
// The Sense HAT's LSM9DS1 as a live sample source: the FIFO is read in bursts (about every 16
// samples), samples are stamped on CLOCK_MONOTONIC by their count at the configured ODR, and
// mapped to UTC through the offset taken at start (so a wall-clock step — NTP, a fake hwclock at
// boot — never moves a ride's times). A FIFO overrun, or a read that falls more than 0.5 s behind
// the sample count, re-anchors the count to the clock; the samples lost are estimated from the
// gap and counted (dropped_samples()).

#include <memory>
#include <vector>

#include "agent/imu/i2c_bus.hpp"
#include "agent/imu/lsm9ds1.hpp"
#include "agent/imu/source.hpp"

namespace paxsense::agent {

class Lsm9ds1Source : public ImuSource {
 public:
  explicit Lsm9ds1Source(const AgentConfig& cfg);  // opens cfg.source.bus
  // For tests: any bus (a register-level fake).
  Lsm9ds1Source(std::unique_ptr<I2cBus> bus, const Lsm9ds1Options& opt);
  bool read(ImuSample* out) override;
  double fs_hz() const override { return static_cast<double>(opt_.odr_hz); }
  std::string describe() const override;
  std::int64_t utc_ms(double t) const override { return utc_.utc_ms(t); }
  std::uint64_t dropped_samples() const override { return dropped_; }
  std::uint64_t overruns() const { return overruns_; }

 private:
  bool refill();
  std::unique_ptr<I2cBus> bus_;
  Lsm9ds1Options opt_;
  Lsm9ds1 dev_;
  std::vector<ImuSample> buf_;
  std::size_t next_ = 0;
  std::uint64_t count_ = 0;  // samples stamped so far (the index of the next one)
  double t_start_ = -1;      // monotonic time of sample 0
  std::uint64_t dropped_ = 0, overruns_ = 0;
  MonotonicUtc utc_;
  std::string bus_name_;
};

}  // namespace paxsense::agent
