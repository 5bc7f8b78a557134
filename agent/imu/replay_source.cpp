#include "agent/imu/replay_source.hpp"

#include <algorithm>
#include <cmath>

#include "common/util/time.hpp"

namespace paxsense::agent {

ReplaySource::ReplaySource(const AgentConfig& cfg) : file_(cfg.source.file), realtime_(cfg.source.realtime), in_(file_), utc0_ms_(utc_now_ms()) {
  if (!in_) throw ConfigError("'source.file': cannot open '" + file_ + "'");
  try {
    reader_ = std::make_unique<CsvLogReader>(in_);
    ImuSample s;
    while (ahead_.size() < 400 && reader_->next(&s)) ahead_.push_back(s);
  } catch (const CsvError& e) {
    throw ConfigError(file_ + ": " + e.what());
  }
  if (ahead_.size() < 2) throw ConfigError(file_ + ": too few samples to replay");
  std::vector<double> dt;
  for (std::size_t i = 1; i < ahead_.size(); ++i) dt.push_back(ahead_[i].time_s - ahead_[i - 1].time_s);
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  fs_ = 1.0 / dt[dt.size() / 2];
  fs_ = std::round(fs_ * 1000.0) / 1000.0;
  t0_ = ahead_.front().time_s;
}

bool ReplaySource::read(ImuSample* out) {
  if (stopping()) return false;
  if (ahead_i_ < ahead_.size()) {
    *out = ahead_[ahead_i_++];
  } else {
    try {
      if (!reader_->next(out)) return false;
    } catch (const CsvError& e) {
      throw std::runtime_error(file_ + ": " + e.what());
    }
  }
  if (realtime_ && !pacer_.wait_until(out->time_s)) return false;
  return true;
}

std::int64_t ReplaySource::utc_ms(double t) const { return utc0_ms_ + static_cast<std::int64_t>(std::llround((t - t0_) * 1000.0)); }

}  // namespace paxsense::agent
