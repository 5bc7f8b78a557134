#include "support/flat_summary.hpp"

#include "common/summary/codec.hpp"

namespace paxsense::testing {

PsdSummary flat_summary(const std::string& device_id, const std::string& car_id, std::uint64_t seq, double level) {
  PsdSummary s;
  s.device_id = device_id;
  s.car_id = car_id;
  s.seq = seq;
  s.ride_seq = static_cast<std::uint32_t>(seq);
  s.ride_start_ms = 1796000000000 + static_cast<std::int64_t>(seq) * 100000;
  s.ride_end_ms = s.ride_start_ms + 60000;
  s.fs_hz = 100;
  s.nperseg = 1024;
  s.n_avg = 10;
  s.first_bin = 4;
  s.psd.assign(304, level);
  return s;
}

std::string flat_summary_wire(const std::string& device_id, const std::string& car_id, std::uint64_t seq, double level) {
  const auto w = encode_summary(flat_summary(device_id, car_id, seq, level));
  return std::string(w.begin(), w.end());
}

}  // namespace paxsense::testing
