#pragma once
// A Linux IIO accelerometer (the kernel's st_lsm6dsx driver serves the LSM9DS1 as "lsm9ds1")
// as a sample source, by polled sysfs reads at a fixed rate: in_accel_{x,y,z}_raw × in_accel_scale
// (m/s² per count) and, when present, in_anglvel_{x,y,z}_raw × in_anglvel_scale (rad/s).
// The device is a sysfs directory, or found by its `name` under /sys/bus/iio/devices. The
// device's sampling_frequency is set to the smallest available rate ≥ the poll rate when it can
// be. Samples are stamped by count at the poll rate on CLOCK_MONOTONIC (a fixed UTC offset, as
// for the LSM9DS1 source); a poll more than 1.5 periods late counts the missed samples as
// dropped and re-anchors on the clock.

#include <array>
#include <string>
#include <vector>

#include "agent/imu/source.hpp"

namespace paxsense::agent {

class IioSource : public ImuSource {
 public:
  // cfg.source.iio_device: a directory, or a device name to look up under iio_root.
  explicit IioSource(const AgentConfig& cfg, const std::string& iio_root = "/sys/bus/iio/devices");
  ~IioSource() override;
  bool read(ImuSample* out) override;
  double fs_hz() const override { return rate_; }
  std::string describe() const override;
  std::int64_t utc_ms(double t) const override { return utc_.utc_ms(t); }
  std::uint64_t dropped_samples() const override { return dropped_; }
  const std::string& directory() const { return dir_; }

 private:
  double read_value(int fd, const char* what) const;
  std::string dir_;
  double rate_;
  std::array<int, 3> accel_fd_{-1, -1, -1}, gyro_fd_{-1, -1, -1};
  double accel_scale_ = 0, gyro_scale_ = 0;
  std::uint64_t count_ = 0, dropped_ = 0;
  double t_start_ = -1;
  MonotonicUtc utc_;
};

}  // namespace paxsense::agent
