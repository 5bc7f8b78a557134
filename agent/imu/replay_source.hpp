#pragma once
// CSV replay of the log format: real time (for demos) or as fast as possible (backfilling
// logs recorded offline). Times map to UTC from the moment the replay starts.

#include <fstream>
#include <memory>

#include "agent/imu/source.hpp"
#include "common/io/csv_log.hpp"

namespace paxsense::agent {

class ReplaySource : public ImuSource {
 public:
  // Reads the header and estimates fs from the first second of samples.
  explicit ReplaySource(const AgentConfig& cfg);
  bool read(ImuSample* out) override;
  double fs_hz() const override { return fs_; }
  std::string describe() const override { return "replay of " + file_; }
  std::int64_t utc_ms(double t) const override;

 private:
  std::string file_;
  bool realtime_;
  std::ifstream in_;
  std::unique_ptr<CsvLogReader> reader_;
  std::vector<ImuSample> ahead_;  // samples read to estimate fs, not yet returned
  std::size_t ahead_i_ = 0;
  double fs_ = 0;
  Pacer pacer_{1.0};
  std::int64_t utc0_ms_;
  double t0_ = 0;
};

}  // namespace paxsense::agent
