// paxsense rides: the rides the segmenter finds in a log.
#include <cmath>
#include <cstdio>

#include "common/dsp/segmenter.hpp"
#include "tools/cli.hpp"

namespace paxsense::cli {

int run_rides(int argc, char** argv) {
  Flags f("paxsense rides [FILE|-]",
          "Detects rides (stop -> move -> stop) in a CSV log and prints CSV start_s,end_s,duration_s,rms_mps2,\n"
          "where rms is of vertical acceleration with its mean removed.");
  if (!parse_or_help(f, argc, argv)) return 0;
  const auto samples = read_log(input_path(f));
  dsp::RideSegmenter seg;
  std::vector<std::pair<double, double>> rides;
  auto on = [&](const std::optional<dsp::RideEvent>& e) {
    if (e && e->kind == dsp::RideEvent::Kind::kEnd && !e->too_short) rides.emplace_back(e->start_s, e->end_s);
  };
  for (const auto& s : samples) on(seg.push(s));
  on(seg.finish());
  std::printf("start_s,end_s,duration_s,rms_mps2\n");
  std::size_t i = 0;
  for (const auto& [a, b] : rides) {
    double sum = 0, sum2 = 0;
    std::size_t n = 0;
    while (i < samples.size() && samples[i].time_s < a) ++i;
    for (std::size_t j = i; j < samples.size() && samples[j].time_s < b; ++j, ++n) {
      const double z = samples[j].accel_g[2] * kStandardGravity;
      sum += z;
      sum2 += z * z;
    }
    const double nn = static_cast<double>(n);
    const double mean = n ? sum / nn : 0;
    const double rms = n ? std::sqrt(std::max(0.0, sum2 / nn - mean * mean)) : 0;
    std::printf("%.3f,%.3f,%.3f,%.6g\n", a, b, b - a, rms);
  }
  return 0;
}

}  // namespace paxsense::cli
