// The table search (EstimatorOptions::Search::kTable, the shipped one): −ℓ on a SpeedTable's
// grid in float kernels (level_terms.hpp), coarse scans over loads and speeds, their minima
// refined on the fine grid, the candidates compared by the exact likelihood, and the interval
// from the profile over load.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <optional>
#include <utility>
#include <vector>

#include "common/estimate/estimator.hpp"
#include "common/estimate/search_terms.hpp"
#include "common/estimate/speed_table.hpp"
#include "common/estimate/table_fit.hpp"
#include "common/io/imu_sample.hpp"

namespace paxsense::estimate {
using namespace detail;
namespace {

constexpr std::size_t kMinimaPerScan = 2;  // coarse scan minima refined into candidates, per scan
// For whole-ride spectra (combs blurred by the ramps, so the coarse scans rank speeds less
// sharply): one minimum more per scan when it nearly ties the best, each refined over ±2 coarse
// cells instead of ±1. The table-vs-exact test's 420 m ride at 60 km/h ranks its true speed third
// in the heavy scan and between two coarse cells (tests/common/estimate/estimator_test.cpp).
constexpr std::size_t kMinimaPerScanWholeRide = 3;
constexpr long kCellReachWholeRide = 2;
// The extra minimum only when its coarse −ℓ is within this of the scan's best (a near tie).
constexpr double kExtraMinimumWithin = 20.0;
// Spectra of few averages (at most EstimatorOptions::few_segments, a ride's first interim
// summary) scan every kFewCoarseStride-th coarse speed (step 1).
constexpr std::size_t kFewCoarseStride = 2;

// A candidate of the search: −ℓ at fine grid point (i, j).
struct Cand {
  double val;
  std::size_t i, j;
};
// The interval's profile over load at one load: −ℓ, the speed index of its minimum, the level.
struct Point {
  double nll, speed_index, log_level;
};
// One thread's buffers of the table search (with TableFit's, table_fit.hpp), kept from one
// estimate to the next so that an estimate allocates nothing once they have grown (about 15
// allocations an estimate before). Each use sizes and fills them first.
struct SearchScratch {
  std::vector<double> scans;
  std::vector<Cand> cands;
  std::vector<std::pair<std::size_t, std::size_t>> refined;
  std::vector<std::pair<double, std::size_t>> minima;
  std::vector<std::pair<double, double>> modes;
  std::vector<Point> prof;
  std::vector<char> done;
};
thread_local SearchScratch t_scratch;

// The profile walk: a profiled load every kWalkPointsPerSide-th of the profile's predicted
// half-width, at most kMaxWalkStride grid loads apart (step 3 of the search); on spectra of few
// averages every kFewWalkPointsPerSide-th, at most kFewMaxWalkStride apart.
constexpr double kWalkPointsPerSide = 3;
constexpr long kMaxWalkStride = 3;
constexpr double kFewWalkPointsPerSide = 2;
constexpr long kFewMaxWalkStride = 4;

// Vertex of the parabola through (−1, a), (0, b), (1, c): offset in [−1, 1] and value.
std::pair<double, double> parabola_min(double a, double b, double c) {
  const double den = a - 2 * b + c;
  if (!(den > 0)) return a < c ? std::pair{-1.0, std::min(a, b)} : std::pair{1.0, std::min(b, c)};
  const double x = std::clamp(0.5 * (a - c) / den, -1.0, 1.0);
  return {x, b + 0.5 * (c - a) * x + 0.5 * den * x * x};
}

}  // namespace

Estimate Estimator::estimate_table(const PsdSummary& s, const std::optional<Prior>& prior,
                                   const std::optional<TrackPrior>& track, const std::optional<SearchHint>& hint) const {
  auto table = table_for(s);
  const SpeedTable& t = *table;
  // The search runs in the table's loads n' = scale·n + offset (the identity on the car's own
  // table, the class car's loads for a calibrated car on its class's table) over the grid points
  // jlo … jhi: the last at or below 0 passengers of the car, the first at or above kMaxPassengers.
  const double scale = map_.scale, offset = map_.offset;
  auto to_car = [&](double table_load) { return (table_load - offset) / scale; };
  // A table load as the car's passengers, within 0 … kMaxPassengers.
  auto in_range = [&](double table_load) { return std::clamp(to_car(table_load), 0.0, kMaxPassengers); };
  const double n_step = t.load(1) - t.load(0);
  const auto grid_at = [&](double n) { return (scale * n + offset - t.load(0)) / n_step; };
  const std::size_t jlo = static_cast<std::size_t>(std::max(0.0, std::floor(grid_at(0) + 1e-9)));
  const std::size_t jhi = static_cast<std::size_t>(std::min(static_cast<double>(t.loads() - 1), std::ceil(grid_at(kMaxPassengers) - 1e-9)));
  const std::size_t span = jhi - jlo + 1;
  // The priors in the table's terms: the load mapped, the track level a' = a·scale² (ClassLoadMap).
  std::optional<Prior> table_prior;
  if (prior) table_prior = Prior{scale * prior->mean + offset, scale * prior->sd};
  std::optional<TrackPrior> table_track = track;
  if (track) table_track->log_level_mean += 2 * std::log(scale);
  const double nd = opt_.noise_ug_per_rthz * 1e-6 * kStandardGravity;
  TableFit fit(t, s, nd * nd, table_prior, opt_.ramp_accel_mps2, table_track);
  // A whole ride too short to reach a cruise speed at the modelled ramps peaks at a·T/2 (T its
  // duration, ride_profile): every cruise speed above that gives the same model, the triangular
  // profile. The speeds searched end at the first table speed at or above it (nv of them) —
  // beyond, a scan only repeats that row (18 % of a short ride's rows on 24 rides of 300–600 m),
  // and its plateau of near-equal values, which the level's warm start varies in the last digits,
  // made local minima that took refinements from real ones.
  const std::size_t nn = t.loads();
  // (An interim summary's ride is still accelerating at the end of a short spectrum: a·T.)
  auto speeds_searched = [&](int ramps) {
    const double v_peak = opt_.ramp_accel_mps2 * 1e-3 * static_cast<double>(s.ride_end_ms - s.ride_start_ms) / ramps;
    if (s.cruise_only || !(opt_.ramp_accel_mps2 > 0) || !(v_peak < t.speed(t.speeds() - 1))) return t.speeds();
    return std::max<std::size_t>(3, static_cast<std::size_t>(std::ceil(t.speed_index(v_peak) - 1e-9)) + 1);
  };
  std::size_t nv = speeds_searched(ride_ramps(s.final));
  auto clamp_i = [&](long i) { return static_cast<std::size_t>(std::clamp<long>(i, 0, static_cast<long>(nv) - 1)); };
  auto clamp_j = [&](long j) { return static_cast<std::size_t>(std::clamp<long>(j, static_cast<long>(jlo), static_cast<long>(jhi))); };

  // 1. Coarse speed scans at a light, a middle and a heavy load: the wheel-delay comb pins the
  //    speed; the best two local minima of each scan, each refined on the fine speeds of its
  //    cell, become candidates (a third per scan cost a fifth of the time and gained nothing
  //    in estimator_accuracy: docs/accuracy.md). With a SearchHint the scans (and step 2b's)
  //    cover the coarse speeds within hint_speed_cells of its speed, 17 of about 76: the
  //    estimates of estimator_accuracy's 6 112 hinted final summaries over four seeds
  //    (PAXSENSE_ACCURACY_HINT, decoded and full precision) were the unhinted ones but one, in
  //    30 % fewer kernel rows. A hint far off leaves the best point's deviance far above the
  //    model's scatter, and step 2d scans every speed.
  std::vector<Cand>& cands = t_scratch.cands;
  cands.clear();
  // (The coarse speeds up to the first at or above the last speed searched.)
  const std::size_t C = SpeedTable::kCoarse, nc = std::min(t.coarse_speeds(), (nv - 1 + C - 1) / C + 1);
  const std::size_t scan_j[3] = {jlo + span / 6, jlo + span / 2, jlo + 5 * span / 6};
  std::vector<double>& scans = t_scratch.scans;  // scans[r * nc + c]: load loads[r], coarse speed c
  // Spectra of few averages (at most EstimatorOptions::few_segments, a ride's first interim
  // summary) take the search's shortcuts: in steps 1, 2, 2b and 3 below.
  const bool few = s.n_avg <= opt_.few_segments;
  // Spectra of few averages scan every kFewCoarseStride-th coarse speed (cstep), here and in step
  // 2b: two Welch averages leave the comb too noisy to rank a coarse cell against its neighbours,
  // and a minimum's refinement (±2 cells, below) reaches every fine speed between scanned ones.
  // 273.7 → 141.6 coarse rows on estimator_bench's 20 s summaries (fine 352.6 → 354.4);
  // estimator_accuracy 20 s in, MAE 12.47 → 12.44 and 11.51 → 11.58 on two seeds, RMSE 17.09 →
  // 17.15 and 15.05 → 15.04, coverage 94.8 → 94.6 % and 95.0 → 95.3 % (docs/accuracy.md).
  const std::size_t cstep = few ? kFewCoarseStride : 1;
  scans.resize(3 * nc);  // (every cstep-th entry of [c_begin, c_end) written by coarse_scans before it is read; only those are read)
  // The coarse speeds the scans cover: all of them, or with a hint those within
  // EstimatorOptions::hint_speed_cells of its speed (the wide search, step 2d, covers all again).
  std::size_t c_begin = 0, c_end = nc;
  if (hint && opt_.hint_speed_cells > 0 && hint->speed_kmh > 0) {
    const double fi = t.speed_index(hint->speed_kmh / 3.6);
    const long ch = std::clamp<long>(std::lround(fi / static_cast<double>(C)), 0, static_cast<long>(nc) - 1);
    const long w = static_cast<long>(opt_.hint_speed_cells);
    c_begin = static_cast<std::size_t>(std::max<long>(0, ch - w));
    c_end = static_cast<std::size_t>(std::min<long>(static_cast<long>(nc), ch + w + 1));
    fit.work().hinted = 1;
  }
  auto coarse_scans = [&](const std::size_t (&loads)[3]) {
    fit.restart_coarse3(loads, c_begin);
    for (std::size_t c = c_begin; c < c_end; c += cstep) {
      double e[3];
      fit.approx_coarse3(c, loads, e);
      for (std::size_t r = 0; r < 3; ++r) scans[r * nc + c] = e[r];
    }
  };
  // A cell of the coarse grid refined on its fine speeds at load j: every fourth fine speed of
  // the cell (every eighth over ±2 cells for whole rides, unless `own_cell`), then steps of 2 and
  // 1 around the best; the result joins the candidates (the same speed found again at another
  // load: the better fit of the two is kept). A cell found again by another scan is refined
  // again at that scan's load: which of a cell's comb minima fits best depends on the load, and
  // step 2's speed descent reaches only ±7 fine speeds. (Refined only once, a calibrated car's
  // 172-passenger ride on seed 99 kept the cell's minimum at 83.5 km/h that the light scan found,
  // 25 fine speeds from the true 78.2, and the search ended at the 300-passenger bound; the
  // middle scan, which found that cell again, refines it to 78.2.)
  auto& refined = t_scratch.refined;  // (coarse cell, load) already refined
  refined.clear();
  auto refine_cell = [&](std::size_t c, std::size_t j, bool own_cell = false) {
    if (std::find(refined.begin(), refined.end(), std::pair{c, j}) != refined.end()) return;
    refined.emplace_back(c, j);
    Cand best_fine{kInf, c * C, j};
    const bool wide = !s.cruise_only && !own_cell;
    const long reach = static_cast<long>(C) * (wide ? kCellReachWholeRide : 1);
    long fs = std::max<long>(1, static_cast<long>(C) / (wide ? 2 : 4));
    // (Each next point's rows asked for before the kernel reads this one's: fit.prefetch.)
    fit.prefetch(clamp_i(static_cast<long>(c * C) - reach), j);
    fit.restart(clamp_i(static_cast<long>(c * C) - reach), j);
    for (long d = -reach; d <= reach; d += fs) {
      const std::size_t i = clamp_i(static_cast<long>(c * C) + d);
      if (d + fs <= reach) fit.prefetch(clamp_i(static_cast<long>(c * C) + d + fs), j);
      const double e = fit.approx(i, j);
      if (e < best_fine.val) best_fine = {e, i, j};
    }
    // Spectra of few averages (at most EstimatorOptions::few_segments, a ride's first interim
    // summary) keep the cell's best point on that first step: their comb pins no speed to a fine
    // step, and the candidate's own descent (step 2: speed steps 4, 2, 1) halves from there. 38
    // of 441 fine rows on estimator_bench's 20 s summaries; estimator_accuracy 20 s in, MAE 12.57
    // → 12.47 and 11.50 → 11.49 on two seeds, coverage within 0.1 point (docs/accuracy.md).
    const long last_fs = few ? fs : 1;
    while (fs > last_fs) {
      fs /= 2;
      const std::size_t i0 = best_fine.i;
      fit.prefetch(clamp_i(static_cast<long>(i0) - fs), j), fit.prefetch(clamp_i(static_cast<long>(i0) + fs), j);
      for (long d : {-fs, fs}) {
        const std::size_t i = clamp_i(static_cast<long>(i0) + d);
        const double e = fit.approx(i, j);
        if (e < best_fine.val) best_fine = {e, i, j};
      }
    }
    auto dup = std::find_if(cands.begin(), cands.end(), [&](const Cand& k) { return k.i + 2 >= best_fine.i && k.i <= best_fine.i + 2; });
    if (dup == cands.end()) {
      cands.push_back(best_fine);
    } else if (best_fine.val < dup->val) {
      *dup = best_fine;
    }
  };
  // The best local minima of a coarse scan, best first: as many as any use of them reads
  // (kMinimaUsed), ordered as a sort of all of them would order them (by value, then speed),
  // kept in order as the scan is read. (A scan's comb has dozens; collecting and sorting them
  // all took 1.4 % of an upload's instructions.)
  auto& minima = t_scratch.minima;
  constexpr std::size_t kMinimaUsed = std::max(kMinimaPerScan, kMinimaPerScanWholeRide);
  auto find_minima = [&](const double* scan) {
    minima.clear();
    for (std::size_t c = c_begin; c < c_end; c += cstep) {
      if (!((c == c_begin || scan[c] <= scan[c - cstep]) && (c + cstep >= c_end || scan[c] <= scan[c + cstep]))) continue;
      const std::pair<double, std::size_t> m{scan[c], c};
      if (minima.size() == kMinimaUsed) {
        if (!(m < minima.back())) continue;
        minima.pop_back();
      }
      minima.insert(std::upper_bound(minima.begin(), minima.end(), m), m);  // (kept in order: at most kMinimaUsed)
    }
  };
  // Three coarse scans (coarse_scans) and their best minima refined into candidates.
  auto scan_and_refine = [&](const std::size_t (&loads)[3]) {
    coarse_scans(loads);
    for (std::size_t r = 0; r < 3; ++r) {
      find_minima(&scans[r * nc]);
      for (std::size_t m = 0; m < minima.size() && m < (s.cruise_only ? kMinimaPerScan : kMinimaPerScanWholeRide); ++m) {
        if (m >= kMinimaPerScan && minima[m].first > minima[0].first + kExtraMinimumWithin) break;
        refine_cell(minima[m].second, loads[r]);
      }
    }
  };
  scan_and_refine(scan_j);

  // 2. For each candidate: a load scan every ~40 passengers, then alternate refinements of the
  //    speed and the load on the fine grid; the candidates are compared by the exact likelihood.
  //    (Every 20 before: 8 float evaluations more per candidate, and most candidates stop after
  //    their load scan; estimator_accuracy 240 12 gave the same model-known and calibrated tables
  //    to the last printed digit, one of estimator_bench's 24 rides moved by 0.6 passengers.)
  double best = kInf;
  std::size_t bi = cands.empty() ? nv / 2 : cands[0].i, bj = jlo + span / 2;
  auto& modes = t_scratch.modes;  // (exact −ℓ, load) of each refined candidate
  modes.clear();
  double best_level = 1;
  const long jstep = std::max<long>(1, std::lround(40.0 * scale / n_step));
  auto refine_candidate = [&](const Cand& cand) {
    std::size_t i = cand.i, j = jlo;
    double val = kInf;
    // Spectra of few averages (at most EstimatorOptions::few_segments, a ride's first interim
    // summary) skip the load scan: their profile over the load is one wide basin (intervals 40–60
    // passengers wide), which the load's halving steps, from half the span, find from the
    // candidate's own scan load. 50 of 403 fine rows on estimator_bench's 20 s summaries;
    // estimator_accuracy 20 s in, MAE 12.47 → 12.47 and 11.49 → 11.51 on two seeds, coverage
    // 94.6 → 94.8 % and 95.0 % (docs/accuracy.md).
    if (few) {
      j = cand.j;
      fit.prefetch(i, j);
      fit.restart(i, j);
      val = fit.approx(i, j);
    } else {
      fit.prefetch(i, jlo);
      fit.restart(i, jlo);
      for (std::size_t jj = jlo; jj <= jhi; jj += jstep) {
        if (jj + jstep <= jhi) fit.prefetch(i, jj + jstep);
        const double e = fit.approx(i, jj);
        if (e < val) val = e, j = jj;
      }
    }
    // A candidate whose load scan is already far behind the best refined one (e^-100 in
    // likelihood) is not refined.
    if (val > best + 100.0) return;
    // Rounds of halving steps along the speed, then the load, from the best point so far (val
    // is −ℓ there): first 4, 2, 1 speeds and S, S/2, …, 1 loads (S the largest power of two
    // ≤ the load scan's step, so that ±(2S − 1) covers the scan's cell), then 2, 1 on both.
    // (Without the scan, S the largest power of two ≤ half the span.)
    const long s_load = static_cast<long>(std::bit_floor(static_cast<unsigned long>(few ? std::max<std::size_t>(1, span / 2) : static_cast<std::size_t>(jstep))));
    // Halving steps from `first` along one axis: *at moves to the better of ±step each time.
    auto descend = [&](std::size_t* at, long first, auto&& clamp, auto&& eval, auto&& prefetch_at) {
      for (long step = first; step >= 1; step /= 2) {
        const std::size_t from = *at;
        prefetch_at(clamp(static_cast<long>(from) - step)), prefetch_at(clamp(static_cast<long>(from) + step));
        for (long d : {-step, step}) {
          const std::size_t to = clamp(static_cast<long>(from) + d);
          if (to == from) continue;
          const double e = eval(to);
          if (e < val) val = e, *at = to;
        }
      }
    };
    for (int round = 0; round < 3; ++round) {
      const std::size_t i0 = i, j0 = j;
      descend(&i, round == 0 ? 4 : 2, clamp_i, [&](std::size_t ii) { return fit.approx(ii, j); }, [&](std::size_t ii) { fit.prefetch(ii, j); });
      descend(&j, round == 0 ? s_load : 2, clamp_j, [&](std::size_t jj) { return fit.approx(i, jj); }, [&](std::size_t jj) { fit.prefetch(i, jj); });
      if (i == i0 && j == j0) break;
    }
    double level = 0;
    val = fit.exact(i, j, &level);
    modes.emplace_back(val, in_range(t.load(j)));
    if (val < best) best = val, bi = i, bj = j, best_level = level;
  };
  // Candidates at different loads compare poorly: keep every speed, but order by value so that
  // the likeliest are refined first.
  std::sort(cands.begin(), cands.end(), [](const Cand& x, const Cand& y) { return x.val < y.val; });
  for (const Cand& cand : cands) refine_candidate(cand);

  // 2b. Whole rides: a coarse speed scan again at the best load found. A scan load far from the
  //     true load can rank the true speed's minimum low in a whole ride's blurred comb (an empty
  //     car's whole ride scanned at 50 passengers put its speed third, 94 behind, and the search
  //     ended at 33 passengers and 71 km/h for 6 at 82; at the fitted 32 passengers that speed
  //     scanned best). Its best minimum, and the second when within kExtraMinimumWithin of it,
  //     are refined when no candidate's speed lies in their cell (refining the second always
  //     cost 33 more fine kernel rows per estimate on estimator_bench, for the same tables in
  //     estimator_accuracy on four seeds), and only within their cell: a wider refinement can
  //     wander off to a neighbouring minimum, as one of the first scans' did (refined at 150
  //     passengers, the cell at 87 km/h gave 75 km/h, and 179 passengers at 85 km/h ended at
  //     198 at 97 km/h). Cruise spectra, whose comb is sharp, showed no such miss in
  //     estimator_accuracy (dMAE_s of the long cruises −0.01 to +0.01), and the scan would cost
  //     them a sixth more kernel work.
  if (!s.cruise_only && !cands.empty()) {
    const std::size_t scan_load = bj;
    std::vector<double>& again = scans;  // reuses the first row
    fit.restart(c_begin, scan_load, true);
    for (std::size_t c = c_begin; c < c_end; c += cstep) again[c] = fit.approx(c, scan_load, true);
    find_minima(again.data());
    const std::size_t before = cands.size();
    for (std::size_t m = 0; m < minima.size() && m < kMinimaPerScan; ++m) {
      if (m > 0 && minima[m].first > minima[0].first + kExtraMinimumWithin) break;
      const std::size_t c = minima[m].second;
      const bool covered = std::any_of(cands.begin(), cands.end(), [&](const Cand& k) { return k.i + C / 2 >= c * C && k.i <= c * C + C / 2; });
      if (covered) continue;
      std::erase_if(refined, [&](const auto& r) { return r.first == c; });
      refine_cell(c, scan_load, true);
    }
    for (std::size_t k = before; k < cands.size(); ++k) refine_candidate(cands[k]);
  }

  // 2c. An interim summary's whole-ride spectrum is of the ride so far, modelled with its traction
  //     ramp only; a short ride may already be braking when it is sent (60 s into the
  //     benchmark's rides, 21 of 902 interim spectra were of the whole ride so far, all of rides
  //     of at most 1 214 m, braking by then: MAE 7.2 passengers and 71 % coverage as the ride so
  //     far, 4.4 and 91 % as finished rides). With EstimatorOptions::interim_braking_model the
  //     braking ride is fitted too: a candidate's load scan and descents from the best point,
  //     whose speed the comb has pinned for either model, and the likelier model is kept.
  //     The other model's mode stays among the modes, so that the interval takes in both when
  //     they fit alike (widen_to_modes).
  // The best point so far with the model it is of (its ramps and speeds searched): steps 2c and 2d
  // search another model and go back to this one unless that found a better point.
  struct Kept {
    double val, level;
    std::size_t i, j, nv;
    int ramps;
  };
  auto keep = [&] { return Kept{best, best_level, bi, bj, nv, fit.ramps()}; };
  auto back_to = [&](const Kept& k) {
    fit.use_ramps(k.ramps), nv = k.nv;
    best = k.val, best_level = k.level, bi = k.i, bj = k.j;
  };
  bool braking_kept = false;
  const std::size_t nv_one = nv;  // the ride so far's speeds (step 2d's wide search goes back to them)
  if (opt_.interim_braking_model && fit.ramps() == 1 && !cands.empty()) {
    ++fit.work().braking_searches;
    const Kept one = keep();
    fit.use_ramps(2);
    best = kInf;
    const std::size_t nv_braking = speeds_searched(2);  // the braking ride's speeds, to its peak a·T/2
    // From the best point's load, and its speed or the braking ride's peak speed (the last of
    // nv_braking) where that is lower: above the peak every speed gives the
    // peak's rows again, so a descent started there stays at the peak. 20 s in (peak 36 km/h,
    // the ride so far's fit mostly faster) estimator_accuracy 960 0, default seed and seed 7:
    // MAE 12.48 → 12.45 and 11.57 → 11.49, RMSE 17.19 → 17.15 and 15.03 → 14.95, coverage 94.7
    // and 95.3 % as before; the braking fit kept in 245 of 960 for 212 (docs/accuracy.md).
    refine_candidate(Cand{0.0, std::min(bi, nv_braking - 1), bj});
    if (!(best < one.val)) {
      back_to(one);
    } else {
      // The braking ride's speeds end at its triangular peak a·T/2 (those above give its rows
      // again), so that the profile and the speed reported stay within it.
      nv = std::min(nv, nv_braking);
      bi = std::min(bi, nv - 1);
      braking_kept = true;
    }
  }

  // 2d. A fit far worse than the model's own scatter means the scans missed the optimum: the
  //     deviance of the best point, 2(−ℓ − −ℓ of the saturated model P = E), is about one per
  //     bin when the model holds (cruise spectra of estimator_accuracy: median 1.05 per bin, at
  //     most 1.78 over 1 776 estimates; whole-ride spectra median 1.65, at most 4.05 of 144).
  //     Above EstimatorOptions::wide_search_deviance per bin, coarse scans at nine loads from 0
  //     to the bound (every eighth of the span) refine their minima as the first scans' were,
  //     and the candidates are compared again (in the model 2c kept). The misses it finds: near-empty cars whose true
  //     speed none of the three first scans ranked among its best minima (on seed 4242's 3 840
  //     rides, 5 passengers at 89 km/h estimated as 63.6 at 38 km/h, −ℓ 1 117 above the
  //     optimum; deviance 23 per bin).
  if (opt_.wide_search_deviance > 0 && !cands.empty() && fit.deviance(best, bj, std::log(best_level)) > opt_.wide_search_deviance * static_cast<double>(t.bins())) {
    ++fit.work().wide_searches;
    // A braking fit kept (step 2c) over a poor fit of the ride so far: the wide search is of the
    // ride so far, whose speeds reach past the braking peak a·T/2 where a braking fit cannot, and
    // the better of its best and the braking fit's is kept. (Searched in the braking model
    // instead, a ride of 2 passengers at 84 km/h stayed at 30.3 at 65.6 km/h 40 s in; 40 s in on
    // three seeds MAE 5.15 → 5.13, 5.23 → 5.22, 5.38 → 5.33, docs/accuracy.md.)
    const Kept braking = keep();
    if (braking_kept) fit.use_ramps(1), nv = nv_one;
    c_begin = 0, c_end = nc;
    const std::size_t before = cands.size();
    for (std::size_t g = 0; g < 3; ++g) {
      const std::size_t loads[3] = {jlo + span * g / 8, jlo + span * (g + 3) / 8, jlo + std::min(span - 1, span * (g + 6) / 8)};
      scan_and_refine(loads);
    }
    for (std::size_t k = before; k < cands.size(); ++k) refine_candidate(cands[k]);
    if (braking_kept && !(best < braking.val)) back_to(braking);
  }

  // 3. The exact likelihood around the best grid point, profiled over speed: at each load the
  //    walk visits (every grid load, or every stride-th, below), a parabola through three speed
  //    points (moved along while its minimum is at an end).
  //    Each load's fits start from the level its neighbour ended at, extrapolated along the walk
  //    (the walk below alternates between the interval's two ends, whose levels differ; started
  //    from the other end's level instead, estimator_bench took 1.63 kernel calls per exact fit
  //    for cruise spectra and 1.38 for whole rides, against 1.44 and 1.04).
  std::vector<Point>& prof = t_scratch.prof;
  prof.resize(nn);  // (an entry is read only once done[] says profile() wrote it)
  std::vector<char>& done = t_scratch.done;
  done.assign(nn, 0);
  std::size_t ridge = bi;
  auto profile = [&](std::size_t j, double log_level) -> const Point& {
    if (done[j]) return prof[j];
    fit.start_from(log_level);
    std::size_t c = std::clamp<std::size_t>(ridge, 1, nv - 2);
    double a = fit.exact(c - 1, j), b = fit.exact(c, j), d = fit.exact(c + 1, j);
    for (int moves = 0; moves < 6; ++moves) {
      if (a < b && c > 1) {
        --c, d = b, b = a, a = fit.exact(c - 1, j);
      } else if (d < b && c + 2 < nv) {
        ++c, a = b, b = d, d = fit.exact(c + 1, j);
      } else {
        break;
      }
    }
    const auto [x, v] = parabola_min(a, b, d);
    ridge = c;
    done[j] = 1;
    return prof[j] = Point{v, static_cast<double>(c) + x, fit.log_level()};
  };
  const std::size_t j0 = bj > jlo ? bj - 1 : bj, j1 = bj < jhi ? bj + 1 : bj;
  const std::size_t i0 = bi > 0 ? bi - 1 : bi, i1 = bi + 1 < nv ? bi + 1 : bi;
  const Inflation inflation = fit.load_variance_inflation(bi, bj, i0, i1, j0, j1, best_level, s);
  double cal_sd = 0;
  // (The information per passenger² of the car: scale² that per table load².)
  const double threshold = interval_threshold(s, inflation.f, scale * scale * inflation.information, to_car(t.load(bj)), &cal_sd);
  // The walk's stride in load grid steps: one, or more where the profile is predicted wide, by its
  // curvature alone: the half-width at which −ℓ, rising by I·Δ²/2, reaches the 95 % level with the
  // fit's inflation F (opt_.interval_threshold · F; not the interval's own threshold, whose
  // factors for whole rides, few segments and the calibration widen the walk, not its stride).
  // Every kWalkPointsPerSide-th of that half-width a profiled load, up to kMaxWalkStride apart. On
  // estimator_bench's spectra (the default car's table, loads 1.2 passengers apart): a ride's first
  // interim summary (two Welch averages) predicts 5–12 loads (strides of 1–3 at a third of that,
  // 2 for 100 of 144; it takes a half, below), and walks about twice as far with its interval's
  // factors (whole ride 2.25, few segments 1.6);
  // whole rides and interim spectra 40 s in (3–8 averages) 3–6 loads (one); cruise spectra of 3–8
  // averages 3–11 (one for 43 of 49), of more 1–4 (one).
  const double info_step = inflation.information * n_step * n_step;
  const double half_width_steps = info_step > 0 ? std::sqrt(2 * opt_.interval_threshold * inflation.f / info_step) : 0.0;
  // Spectra of few averages: a profiled load every half of that half-width, up to
  // kFewMaxWalkStride apart (strides of 2–4 there; the profile, one wide basin, is near enough a
  // parabola over that reach that the vertex and the crossings, parabolas through points a stride
  // apart, stay put): 78.3 → 53.5 fine rows on estimator_bench's 20 s summaries; estimator_accuracy
  // 20 s in, with the coarse stride above, MAE 12.44 → 12.48 and 11.58 → 11.57 on two seeds, RMSE
  // 17.15 → 17.19 and 15.04 → 15.03, coverage 94.6 → 94.7 % and 95.3 % (docs/accuracy.md).
  const long stride = std::clamp<long>(static_cast<long>(half_width_steps / (few ? kFewWalkPointsPerSide : kWalkPointsPerSide)), 1,
                                       few ? kFewMaxWalkStride : kMaxWalkStride);
  std::size_t jm = bj;
  profile(jm, std::log(best_level));
  // Walk down and up from the best load until the profile rises past the threshold; a lower
  // value found on the way becomes the centre, and the walk goes on from it. (The walk went on
  // to threshold + 1 before: 7 exact-phase kernel calls more per estimate for no estimate or interval
  // changed on estimator_bench's 24 rides; see TableFit::exact, table_fit.hpp, for the accuracy tables.)
  long lo = static_cast<long>(jm), hi = static_cast<long>(jm);
  // The profiled load next to j in direction dir within [lo, hi] (at most a stride away), or j.
  auto next = [&](long j, int dir) {
    for (long k = 1; k <= stride; ++k) {
      const long nj = j + dir * k;
      if (nj < lo || nj > hi) break;
      if (done[nj]) return nj;
    }
    return j;
  };
  // The level for the load after j in direction dir: j's, extrapolated along the walk's last step.
  auto start_at = [&](long j, int dir) {
    const long back = next(j, -dir);
    const double la = prof[j].log_level;
    return back != j ? 2 * la - prof[back].log_level : la;
  };
  for (int guard = 0; guard < static_cast<int>(nn) * 2; ++guard) {
    const double floor = prof[jm].nll;
    const long lo_next = std::max(lo - stride, static_cast<long>(jlo)), hi_next = std::min(hi + stride, static_cast<long>(jhi));
    for (long j : {lo_next, hi_next})
      if (j != lo && j != hi)
        for (long d = -1; d <= 1; ++d) fit.prefetch(clamp_i(std::lround(prof[j == lo_next ? lo : hi].speed_index) + d), static_cast<std::size_t>(j));
    bool grew = false;
    if (lo > static_cast<long>(jlo) && prof[lo].nll - floor <= threshold) {
      ridge = static_cast<std::size_t>(std::lround(prof[lo].speed_index));
      const double from = start_at(lo, -1);
      lo = lo_next;
      if (profile(static_cast<std::size_t>(lo), from).nll < prof[jm].nll) jm = static_cast<std::size_t>(lo);
      grew = true;
    }
    if (hi < static_cast<long>(jhi) && prof[hi].nll - floor <= threshold) {
      ridge = static_cast<std::size_t>(std::lround(prof[hi].speed_index));
      const double from = start_at(hi, +1);
      hi = hi_next;
      if (profile(static_cast<std::size_t>(hi), from).nll < prof[jm].nll) jm = static_cast<std::size_t>(hi);
      grew = true;
    }
    if (!grew) break;
  }

  // 4. Estimate: the vertex of the parabola through the profile's three lowest grid points;
  //    interval: where the profile crosses vertex + threshold, by a parabola through the points
  //    around each crossing (linear where that fails), or the bound when it never crosses. (With
  //    a stride, the points a stride apart; linear where the walk's last step to the bound was
  //    shorter.)
  Estimate e;
  double vertex = prof[jm].nll, n_hat = t.load(jm), speed_index = prof[jm].speed_index;
  const long jm_l = static_cast<long>(jm), below = next(jm_l, -1), above = next(jm_l, +1);
  if (below != jm_l && above != jm_l && jm_l - below == above - jm_l) {
    const auto [x, v] = parabola_min(prof[below].nll, prof[jm].nll, prof[above].nll);
    vertex = v;
    n_hat = t.load(jm) + x * static_cast<double>(above - jm_l) * n_step;
    const long side = x < 0 ? below : above;
    speed_index += std::fabs(x) * (prof[side].speed_index - prof[jm].speed_index);
  }
  const double level_at = vertex + threshold;
  auto crossing = [&](int dir) {
    long j = static_cast<long>(jm);
    while (true) {
      const long nj = next(j, dir);
      if (nj == j) return dir < 0 ? t.load(static_cast<std::size_t>(lo)) : t.load(static_cast<std::size_t>(hi));
      if (prof[nj].nll > level_at) break;
      j = nj;
    }
    // Crossing between j (inside) and jo (outside), h loads apart.
    const long jo = next(j, dir), h = std::labs(jo - j);
    const double yi = prof[j].nll, yo = prof[jo].nll;
    double x = (level_at - yi) / (yo - yi);  // linear, in [0, 1]
    const long jb = next(j, -dir);           // a third point further inside, when there is one
    if (jb != j && std::labs(j - jb) == h) {
      // Parabola through (−1, yb), (0, yi), (1, yo): y = yi + β x + γ x².
      const double yb = prof[jb].nll;
      const double gam = 0.5 * (yo + yb) - yi, beta = 0.5 * (yo - yb);
      if (gam > 0) {
        const double disc = beta * beta + 4 * gam * (level_at - yi);
        if (disc >= 0) {
          const double r = (-beta + std::sqrt(disc)) / (2 * gam);
          if (r >= 0 && r <= 1) x = r;
        }
      }
    }
    return t.load(static_cast<std::size_t>(j)) + dir * x * static_cast<double>(h) * n_step;
  };
  e.passengers = in_range(n_hat);
  e.passengers_low = std::min(in_range(crossing(-1)), e.passengers);
  e.passengers_high = std::max(in_range(crossing(+1)), e.passengers);
  widen_to_modes(modes, level_at, &e);
  if (opt_.average_speed_modes) average_over_modes(modes, vertex, inflation.f, &e);
  e.speed_kmh = t.speed_at(speed_index) * 3.6;
  const double at_estimate = fit.exact(static_cast<std::size_t>(std::lround(prof[jm].speed_index)), jm, &e.track_level);
  e.deviance_per_bin = fit.deviance(at_estimate, jm, fit.log_level()) / static_cast<double>(t.bins());
  e.track_level /= scale * scale;
  e.neg_log_likelihood = vertex;
  e.variance_inflation = inflation.f;
  e.calibration_sd = cal_sd;
  e.at_bound = e.passengers < 0.5 || e.passengers > kMaxPassengers - 0.5;
  e.work = fit.work();
  e.ramps = fit.ramps();
  return e;
}

}  // namespace paxsense::estimate
