#include "accuracy/ride.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "common/sim/line_simulator.hpp"
#include "common/summary/ride_summarizer.hpp"

namespace paxsense::bench {

bool simulate(const AccuracySettings& settings, const CarClass& real, Row& r, PsdSummary* full, double* cruise_mps,
              std::vector<PsdSummary>* interims) {
  sim::Line line;
  line.dwell_s = 15;
  line.accel_mps2 = settings.fleet_accel;
  line.segments.push_back({r.length, r.track, r.track_seed, r.kmh, r.n});
  sim::SimOptions o;
  o.sensor_x_m = r.x;
  o.seed = r.sim_seed;
  sim::LineSimulator s(real, line, o);
  const auto& t = s.truth()[0];
  r.cruise_s = t.cruise_end_s - t.cruise_start_s;
  *cruise_mps = t.cruise_mps;
  SummarizerOptions so;
  so.position_m = r.x;
  so.epoch_ms = 1796000000000;
  if (settings.min_cruise_segments > 0) so.min_cruise_segments = settings.min_cruise_segments;
  so.interim_every_s = interims ? kHintInterimS : settings.interim_s;
  std::vector<PsdSummary> out;
  RideSummarizer rs(so, [&](const RideOutput& ro) { out.push_back(ro.summary); });
  ImuSample x;
  while (s.next(&x)) rs.push(x);
  rs.finish();
  const auto finals = std::count_if(out.begin(), out.end(), [](const PsdSummary& p) { return p.final; });
  if (finals != 1) {
    std::printf("ride (%d pax, %.0f km/h, class %d, %.0f m, x %.2f): segmenter found %zu rides, skipped\n", r.n, r.kmh, r.track, r.length, r.x,
                static_cast<std::size_t>(finals));
    return false;
  }
  if (settings.interim_s > 0) {  // the ride so far at interim_s: its first interim summary (with hints: the one at interim_s)
    auto first = std::find_if(out.begin(), out.end(), [](const PsdSummary& p) { return !p.final; });
    if (interims) {
      const auto k = static_cast<std::ptrdiff_t>(std::lround(settings.interim_s / kHintInterimS)) - 1;
      first = std::count_if(out.begin(), out.end(), [](const PsdSummary& p) { return !p.final; }) > k ? out.begin() + k : out.end();
      if (first != out.end()) interims->assign(out.begin(), first);
    }
    if (first == out.end()) {
      std::printf("ride (%d pax, %.0f km/h, %.0f m): over before its first interim summary, skipped\n", r.n, r.kmh, r.length);
      return false;
    }
    *full = *first;
    if (settings.interim_as_final) full->final = true;
    return true;
  }
  *full = out.back();
  if (interims)
    for (const PsdSummary& p : out)
      if (!p.final) interims->push_back(p);
  return true;
}

Row random_row(std::mt19937_64& rng, int i, double bogie_x) {
  std::uniform_real_distribution<double> U(0, 1);
  Row r{};
  r.n = static_cast<int>(std::lround(250 * U(rng)));
  r.kmh = 30 + 60 * U(rng);
  r.length = std::round(600 + 2400 * U(rng));
  r.track = 3 + static_cast<int>(4 * U(rng)) % 4;
  r.x = (i % 2) ? bogie_x : 0.0;
  r.air = (i / 2) % 2;
  return r;
}

}  // namespace paxsense::bench
