#include "agent/imu/lsm9ds1_source.hpp"

#include <chrono>
#include <cmath>
#include <thread>

#include "common/util/log_line.hpp"
#include "common/util/time.hpp"

namespace paxsense::agent {

namespace {
Lsm9ds1Options options_from(const SourceConfig& s) {
  Lsm9ds1Options o;
  o.odr_hz = s.odr_hz;
  o.accel_bw_hz = s.accel_bw_hz;
  o.ag_address = static_cast<std::uint8_t>(s.ag_address);
  o.mag_address = static_cast<std::uint8_t>(s.mag_address);
  o.magnetometer = s.magnetometer;
  return o;
}
}  // namespace

Lsm9ds1Source::Lsm9ds1Source(const AgentConfig& cfg) : Lsm9ds1Source(std::make_unique<LinuxI2cBus>(cfg.source.bus), options_from(cfg.source)) {
  bus_name_ = cfg.source.bus;
}

Lsm9ds1Source::Lsm9ds1Source(std::unique_ptr<I2cBus> bus, const Lsm9ds1Options& opt)
    : bus_(std::move(bus)), opt_(opt), dev_(*bus_, opt), bus_name_("(injected bus)") {
  dev_.init();
}

std::string Lsm9ds1Source::describe() const {
  return "LSM9DS1 on " + bus_name_ + " at " + std::to_string(opt_.odr_hz) + " Hz (" + std::to_string(dropped_) + " samples dropped, " +
         std::to_string(overruns_) + " FIFO overruns)";
}

bool Lsm9ds1Source::refill() {
  const double dt = 1.0 / static_cast<double>(opt_.odr_hz);
  buf_.clear();
  next_ = 0;
  // Wait for about half a FIFO, in slices so a stop request is seen quickly.
  for (int i = 0; i < 100 && !stopping(); ++i) {
    std::this_thread::sleep_for(std::chrono::duration<double>(std::min(0.05, 16 * dt)));
    bool overrun = false;
    dev_.read_fifo(&buf_, &overrun);
    if (buf_.empty()) continue;
    const double now = monotonic_s();
    const double newest_by_count = t_start_ + static_cast<double>(count_ + buf_.size() - 1) * dt;
    if (t_start_ < 0) {
      t_start_ = now - static_cast<double>(buf_.size() - 1) * dt;
    } else if (overrun || std::fabs(now - newest_by_count) > 0.5) {
      // Samples were lost (or the count drifted from the clock): re-anchor on the clock.
      const double gap = now - newest_by_count;
      const auto lost = gap > 0 ? static_cast<std::uint64_t>(std::llround(gap / dt)) : 0;
      if (overrun) ++overruns_;
      dropped_ += lost;
      count_ += lost;
      if (gap < 0) t_start_ += gap;  // the device ran fast: pull the timeline back
      LogLine() << "paxsense-agent: LSM9DS1 " << (overrun ? "FIFO overrun" : "timing slip") << ", about " << lost
                << " samples lost (" << dropped_ << " in all)";
    }
    for (auto& s : buf_) s.time_s = t_start_ + static_cast<double>(count_++) * dt;
    return true;
  }
  return false;
}

bool Lsm9ds1Source::read(ImuSample* out) {
  while (next_ >= buf_.size()) {
    if (stopping()) return false;
    if (!refill()) {
      if (stopping()) return false;
      throw std::runtime_error("LSM9DS1 delivered no samples for 5 s");
    }
  }
  *out = buf_[next_++];
  return true;
}

}  // namespace paxsense::agent
