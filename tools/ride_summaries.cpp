#include "tools/ride_summaries.hpp"

#include "common/summary/codec.hpp"
#include "tools/cli.hpp"

namespace paxsense::cli {

std::vector<RideOutput> ride_summaries(const std::vector<ImuSample>& samples, double position_m, std::size_t nperseg) {
  SummarizerOptions so;
  so.fs_hz = estimate_fs(samples);
  so.position_m = position_m;
  so.nperseg = nperseg;
  so.epoch_ms = 1767225600000;  // 2026-01-01T00:00:00Z; reports use log seconds
  std::vector<RideOutput> out;
  RideSummarizer rs(so, [&](const RideOutput& r) {
    RideOutput o = r;
    o.summary = decode_summary(encode_summary(r.summary));
    out.push_back(o);
  });
  for (const auto& s : samples) rs.push(s);
  rs.finish();
  return out;
}

}  // namespace paxsense::cli
