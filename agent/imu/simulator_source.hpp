#pragma once
// The simulator as a sample source: one car (its own seed) running a random line of
// `rides` rides with boarding and alighting, paced in real time (× time_scale) or as fast as
// possible. Summary times count simulated seconds from the source's start.

#include <memory>

#include "agent/imu/source.hpp"
#include "common/sim/line_simulator.hpp"

namespace paxsense::agent {

class SimulatorSource : public ImuSource {
 public:
  explicit SimulatorSource(const AgentConfig& cfg);
  bool read(ImuSample* out) override;
  double fs_hz() const override { return fs_; }
  std::string describe() const override;
  std::int64_t utc_ms(double t) const override;

 private:
  double fs_;
  SourceConfig src_;
  std::unique_ptr<sim::LineSimulator> sim_;
  Pacer pacer_;
  std::int64_t utc0_ms_;
};

}  // namespace paxsense::agent
