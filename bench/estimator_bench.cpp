// Estimator speed: microseconds per estimate on one core, tables warm, for the table search
// (shipped) and the exact search (reference), over simulated rides of both car classes at both
// sensor positions; plus what a table costs to build and hold. Prints figures; asserts nothing.
// The table search's kernel rows per estimate (Estimate::work) count its work independently of
// the machine's speed: compare those when this machine's timings are noisy.
//   build/bench/estimator_bench [rides=24] [repeats=50] [table]   (table: without the exact search)
// "table+h": the summaries that have a hint from their ride's earlier interim summaries' estimates,
// searched with it (SearchHint), as the server does; "same-h" the same summaries without it.
// "prev-any", "prev-30": a ride's first interim summary with the prior and the load hint of the
// car's previous ride's estimate, a load unrelated to the ride's and one within ±30 passengers of it. "table-1": interim spectra fitted as the ride so far only (EstimatorOptions::interim_braking_model
// false), for the cost of fitting them as braking rides too.
#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "common/estimate/estimator.hpp"
#include "common/estimate/speed_table.hpp"
#include "common/io/imu_sample.hpp"
#include "common/sim/line_simulator.hpp"
#include "common/summary/codec.hpp"
#include "common/summary/ride_summarizer.hpp"
#include "common/vehicle/car_class.hpp"

using namespace paxsense;
using Clock = std::chrono::steady_clock;

namespace {

struct Ride {
  PsdSummary summary;
  bool air = false;
  // A summary's earlier interim summaries (every 20 s before it), and the hint their estimates
  // give it in turn, as on the server (SearchHint: an interim spectrum 40 s in gets the load of
  // the one 20 s in, whose two averages pin no speed; a ride's first gets none).
  std::vector<PsdSummary> earlier;
  std::optional<estimate::SearchHint> hint;
  // A ride's first interim summary: its true load, and the load hints the car's previous ride
  // would give it on the server (SearchHint without a speed): a load unrelated to the ride's
  // (drawn from 0-250) and the ride's load changed at the stop by up to ±30 passengers.
  int n = -1;
  std::optional<estimate::SearchHint> previous_any, previous_near;
};

// One ride's final summary; with interim_s > 0 its interim summary interim_s seconds in instead
// (the ride so far), when that is of the whole ride so far (no cruise spectrum yet). earlier: the
// ride's interim summaries (every 20 s) before the one returned. load: set to n.
bool simulate(const CarClass& car, int n, double kmh, double length, int track, double x, std::uint64_t seed, PsdSummary* out,
              double interim_s = 0, std::vector<PsdSummary>* earlier = nullptr, int* load = nullptr) {
  if (load) *load = n;
  sim::Line line;
  line.dwell_s = 15;
  line.segments.push_back({length, track, seed, kmh, n});
  sim::SimOptions o;
  o.sensor_x_m = x;
  o.seed = seed + 1;
  sim::LineSimulator s(car, line, o);
  SummarizerOptions so;
  so.position_m = x;
  so.epoch_ms = 1796000000000;
  so.interim_every_s = earlier ? 20.0 : interim_s;
  std::vector<PsdSummary> got;
  RideSummarizer rs(so, [&](const RideOutput& ro) { got.push_back(ro.summary); });
  ImuSample smp;
  while (s.next(&smp)) rs.push(smp);
  rs.finish();
  // (With earlier: the interim summary interim_s in of those made every 20 s, and the ones before it.)
  const std::size_t at = interim_s > 0 && earlier ? static_cast<std::size_t>(std::lround(interim_s / 20.0)) - 1 : 0;
  if (interim_s > 0) {
    if (got.size() <= at || got[at].final || got[at].cruise_only) return false;
  } else if (std::count_if(got.begin(), got.end(), [](const PsdSummary& p) { return p.final; }) != 1 || !got.back().final) {
    return false;
  }
  *out = decode_summary(encode_summary(interim_s > 0 ? got[at] : got.back()));
  if (earlier)
    for (std::size_t k = 0; k < (interim_s > 0 ? at : got.size()); ++k)
      if (!got[k].final) earlier->push_back(decode_summary(encode_summary(got[k])));
  return true;
}

double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// The spectra a figure is of: cruise spectra, final whole-ride spectra, interim whole-ride ones
// 40 s into a ride (six Welch averages) and a ride's first, 20 s in (two averages).
enum class Kind { kCruise, kWholeRide, kInterim, kFirstInterim };
Kind kind_of(const PsdSummary& s) {
  return s.cruise_only ? Kind::kCruise : s.final ? Kind::kWholeRide : s.n_avg <= 2 ? Kind::kFirstInterim : Kind::kInterim;
}
const char* kind_name(Kind k) {
  return k == Kind::kCruise ? "cruise" : k == Kind::kWholeRide ? "whole ride" : k == Kind::kInterim ? "interim 40 s" : "interim 20 s";
}

// Hints: kAll, every ride of the kind without its hint; kHinted, the rides that have a hint
// (Ride::hint) with it; kHintedAlone, the same rides without it; kPreviousAny and kPreviousNear,
// the rides with a previous ride's load hint (Ride::previous_any, previous_near) with that hint.
enum class Hints { kAll, kHinted, kHintedAlone, kPreviousAny, kPreviousNear };
const std::optional<estimate::SearchHint>& hint_of(const Ride& r, Hints h) {
  static const std::optional<estimate::SearchHint> none;
  return h == Hints::kHinted ? r.hint : h == Hints::kPreviousAny ? r.previous_any : h == Hints::kPreviousNear ? r.previous_near : none;
}
void time_search(const char* name, const std::vector<Ride>& rides, const estimate::Estimator& steel, const estimate::Estimator& air,
                 int repeats, Kind kind, Hints hints = Hints::kAll) {
  std::vector<double> us;
  double fine = 0, coarse = 0, wide = 0, braking = 0, rechecks = 0;  // kernel rows, wide and braking searches, load hints' rechecks (Estimate::work), summed
  for (int r = 0; r < repeats; ++r)
    for (const auto& ride : rides) {
      // (kHintedAlone: the rides kHinted times, without their hint.)
      if (kind_of(ride.summary) != kind || (hints != Hints::kAll && !hint_of(ride, hints == Hints::kHintedAlone ? Hints::kHinted : hints)))
        continue;
      const estimate::Estimator& est = ride.air ? air : steel;
      // (The previous ride's estimate is the prior too, as on the server.)
      std::optional<estimate::Prior> prior;
      if (hints == Hints::kPreviousAny || hints == Hints::kPreviousNear)
        prior = estimate::from_previous_ride(hint_of(ride, hints)->passengers, false, est.car()).prior;
      const auto t0 = Clock::now();
      const auto e = est.estimate(ride.summary, prior, std::nullopt, hint_of(ride, hints));
      const auto t1 = Clock::now();
      if (e.n_avg == 0) std::abort();
      us.push_back(1e6 * seconds(t0, t1));
      fine += e.work.fine_rows, coarse += e.work.coarse_rows, wide += e.work.wide_searches, braking += e.ramps == 2 && e.work.braking_searches;
      rechecks += e.work.load_hint_rechecks;
    }
  if (us.empty()) return;
  std::sort(us.begin(), us.end());
  double sum = 0;
  for (double u : us) sum += u;
  const double n = static_cast<double>(us.size());
  std::printf("%-8s %-12s %6zu estimates: mean %9.1f us  p50 %9.1f us  p99 %9.1f us", name, kind_name(kind), us.size(), sum / n,
              us[us.size() / 2], us[std::min(us.size() - 1, us.size() * 99 / 100)]);
  if (fine + coarse > 0) std::printf("  kernel rows: %.1f fine + %.1f coarse", fine / n, coarse / n);
  if (wide > 0) std::printf("  wide searches: %.0f", wide);
  if (rechecks > 0) std::printf("  load hints rechecked: %.0f", rechecks);
  if (kind == Kind::kInterim || kind == Kind::kFirstInterim) std::printf("  braking fit kept: %.0f", braking);
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  const int n_rides = argc > 1 ? std::atoi(argv[1]) : 24;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 50;
  // A third argument "table" leaves the exact search out (for profiling the table search alone).
  const bool with_exact = !(argc > 3 && std::string(argv[3]) == "table");
  const CarClass steel = builtin_car_class("metro-zhou2009"), air = builtin_car_class("metro-zhou2009-air");
  std::mt19937_64 rng(424242);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<Ride> rides;
  for (int i = 0; i < n_rides; ++i) {
    const bool is_air = (i / 2) % 2;
    const double x = (i % 2) ? steel.bogie_half_distance_m : 0.0;
    // Every sixth ride short (whole-ride spectrum), the others 600–3000 m.
    const double length = i % 6 == 5 ? 500 : 600 + 2400 * U(rng);
    Ride r;
    r.air = is_air;
    if (simulate(is_air ? air : steel, static_cast<int>(std::lround(250 * U(rng))), 30 + 60 * U(rng), length, 3 + i % 4, x, rng(), &r.summary, 0,
                 &r.earlier))
      rides.push_back(r);
  }
  // Short rides (300–600 m, whole-ride spectra) beside them, so that the whole-ride figure is of
  // more than the few short rides above.
  const int n_short = n_rides;
  for (int i = 0, tries = 0; i < n_short && tries < 4 * n_short; ++tries) {
    const bool is_air = (i / 2) % 2;
    const double x = (i % 2) ? steel.bogie_half_distance_m : 0.0;
    Ride r;
    r.air = is_air;
    if (simulate(is_air ? air : steel, static_cast<int>(std::lround(250 * U(rng))), 30 + 60 * U(rng), 300 + 300 * U(rng), 3 + i % 4, x, rng(),
                 &r.summary, 0, &r.earlier) &&
        !r.summary.cruise_only)
      rides.push_back(r), ++i;
  }
  // Interim summaries whose spectrum is of the whole ride so far, as agents send them every
  // interim_every_s while a car moves: n_rides first interim summaries at_s into rides of
  // length_m + [0, span_m).
  auto add_interims = [&](double at_s, double length_m, double span_m) {
    int added = 0;
    for (int i = 0, tries = 0; i < n_rides && tries < 4 * n_rides; ++tries) {
      const bool is_air = (i / 2) % 2;
      const double x = (i % 2) ? steel.bogie_half_distance_m : 0.0;
      Ride r;
      r.air = is_air;
      if (simulate(is_air ? air : steel, static_cast<int>(std::lround(250 * U(rng))), 30 + 60 * U(rng), length_m + span_m * U(rng), 3 + i % 4, x,
                   rng(), &r.summary, at_s, &r.earlier, &r.n))
        rides.push_back(r), ++i, ++added;
    }
    return added;
  };
  // 40 s into rides of 500-1500 m; and a ride's first, 20 s in (two Welch averages, the ride still
  // accelerating), of rides of 500-3000 m: the dearest estimate, its likelihood nearly flat
  // across speeds.
  const int interims = add_interims(40, 500, 1000);
  const int first_interims = add_interims(20, 500, 2500);
  int whole = 0;
  for (const auto& r : rides) whole += kind_of(r.summary) == Kind::kWholeRide;
  // The previous ride's load hints of the first interim summaries (a generator of their own: the
  // rides are the same as without them).
  {
    std::mt19937_64 prev_rng(515151);
    for (auto& r : rides)
      if (kind_of(r.summary) == Kind::kFirstInterim && r.n >= 0) {
        r.previous_any = estimate::SearchHint{0, 250 * U(prev_rng)};
        r.previous_near = estimate::SearchHint{0, std::clamp(r.n + 30 * (2 * U(prev_rng) - 1), 0.0, 250.0)};
      }
  }
  std::printf("%zu simulated rides (%d whole-ride spectra: every sixth of %d rides of 600-3000 m, and %d of 300-600 m; %d interim "
              "whole-ride spectra, 40 s into rides of 500-1500 m; %d first interim spectra, 20 s into rides of 500-3000 m), both classes, centre and "
              "bogie mounts\n",
              rides.size(), whole, n_rides, n_short, interims, first_interims);

  estimate::EstimatorOptions table_opt, exact_opt;
  exact_opt.search = estimate::EstimatorOptions::Search::kExact;
  const estimate::Estimator steel_t(steel, table_opt), air_t(air, table_opt), steel_x(steel, exact_opt), air_x(air, exact_opt);

  // Table build for one class and position (bank included), and its size.
  {
    const auto t0 = Clock::now();
    const auto bank = estimate::get_model_bank(steel, estimate::bank_key(steel, rides[0].summary, table_opt), estimate::kTableLoads);
    const auto t1 = Clock::now();
    const estimate::SpeedTable table(bank, table_opt.min_speed_kmh / 3.6, table_opt.max_speed_kmh / 3.6, table_opt.table_phase_step_rad);
    const auto t2 = Clock::now();
    table.ramp(0, 0);
    const auto t3 = Clock::now();
    std::printf("table (one class, one sensor position): %zu speeds x %zu loads x %zu bins, %.1f MB; build %.2f s (+ model bank %.2f s); "
                "ramp part %.2f s on first whole-ride spectrum\n",
                table.speeds(), table.loads(), table.bins(), static_cast<double>(table.bytes()) / 1e6, seconds(t1, t2), seconds(t0, t1), seconds(t2, t3));
  }
  // Warm every table and bank the timed loops use.
  for (const auto& r : rides) {
    (r.air ? air_t : steel_t).estimate(r.summary);
    if (with_exact) (r.air ? air_x : steel_x).estimate(r.summary);
  }
  // Each final summary's hint from its interim summaries' estimates in turn (as EstimationService).
  int hinted = 0;
  for (auto& r : rides) {
    for (const PsdSummary& p : r.earlier) {
      const auto e = (r.air ? air_t : steel_t).estimate(p, std::nullopt, std::nullopt, r.hint);
      r.hint = estimate::search_hint(e.speed_kmh, e.passengers, e.n_avg, e.poor_fit);
    }
    hinted += r.hint.has_value();
  }
  for (Kind k : {Kind::kCruise, Kind::kWholeRide, Kind::kInterim, Kind::kFirstInterim}) time_search("table", rides, steel_t, air_t, repeats, k);
  // The same summaries with their hints, as the server estimates them after their rides' earlier
  // interim summaries (only those with a hint: a ride's first interim summary has none).
  std::printf("hints (SearchHint from the ride's interim summaries, every 20 s): %d of %zu rides\n", hinted, rides.size());
  for (Kind k : {Kind::kCruise, Kind::kWholeRide, Kind::kInterim}) {
    time_search("table+h", rides, steel_t, air_t, repeats, k, Hints::kHinted);
    time_search("same-h", rides, steel_t, air_t, repeats, k, Hints::kHintedAlone);
  }
  // A ride's first interim summary with the load of the car's previous ride, as the server
  // estimates it when that ride's final estimate is under 30 min old (the "table" line above: the
  // same summaries without it).
  time_search("prev-any", rides, steel_t, air_t, repeats, Kind::kFirstInterim, Hints::kPreviousAny);
  time_search("prev-30", rides, steel_t, air_t, repeats, Kind::kFirstInterim, Hints::kPreviousNear);
  {  // What fitting interim spectra as braking rides too costs (EstimatorOptions::interim_braking_model).
    estimate::EstimatorOptions one = table_opt;
    one.interim_braking_model = false;
    const estimate::Estimator steel_1(steel, one), air_1(air, one);
    for (const auto& r : rides)
      if (kind_of(r.summary) == Kind::kInterim || kind_of(r.summary) == Kind::kFirstInterim) (r.air ? air_1 : steel_1).estimate(r.summary);
    for (Kind k : {Kind::kInterim, Kind::kFirstInterim}) time_search("table-1", rides, steel_1, air_1, repeats, k);
  }
  if (with_exact)
    for (Kind k : {Kind::kCruise, Kind::kWholeRide, Kind::kInterim, Kind::kFirstInterim}) time_search("exact", rides, steel_x, air_x, 1, k);
  return 0;
}
