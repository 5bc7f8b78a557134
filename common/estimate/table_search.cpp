// The table search's set-up, its order of steps, and steps 1 and 2: the coarse scans, their
// minima refined into candidates, and the candidates refined (table_search.hpp).
#include "common/estimate/table_search.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <optional>
#include <utility>
#include <vector>

#include "common/estimate/estimator.hpp"
#include "common/io/imu_sample.hpp"

namespace paxsense::estimate {
namespace detail {
namespace {

// For whole-ride spectra (combs blurred by the ramps, so the coarse scans rank speeds less
// sharply): one minimum more per scan when it nearly ties the best, each refined over ±2 coarse
// cells instead of ±1. The table-vs-exact test's 420 m ride at 60 km/h ranks its true speed third
// in the heavy scan and between two coarse cells (tests/common/estimate/table_search_test.cpp).
constexpr std::size_t kMinimaPerScanWholeRide = 3;
constexpr long kCellReachWholeRide = 2;
// Spectra of few averages (at most EstimatorOptions::few_segments, a ride's first interim
// summary) scan every kFewCoarseStride-th coarse speed (step 1).
constexpr std::size_t kFewCoarseStride = 2;

thread_local SearchScratch t_scratch;

// The table's load grid position of the car's n passengers.
double grid_at(const SpeedTable& t, const ClassLoadMap& m, double n) { return (m.scale * n + m.offset - t.load(0)) / (t.load(1) - t.load(0)); }

// The priors in the table's terms: the load mapped, the track level a' = a·scale² (ClassLoadMap).
std::optional<Prior> table_prior(const std::optional<Prior>& prior, const ClassLoadMap& m) {
  if (!prior) return std::nullopt;
  return Prior{m.scale * prior->mean + m.offset, m.scale * prior->sd};
}
std::optional<TrackPrior> table_track(std::optional<TrackPrior> track, const ClassLoadMap& m) {
  if (track) track->log_level_mean += 2 * std::log(m.scale);
  return track;
}
double noise_floor(const EstimatorOptions& opt) {
  const double nd = opt.noise_ug_per_rthz * 1e-6 * kStandardGravity;
  return nd * nd;
}

}  // namespace

TableSearch::TableSearch(const Estimator& est, const SpeedTable& t, const PsdSummary& s, const std::optional<Prior>& prior,
                         const std::optional<TrackPrior>& track, const std::optional<SearchHint>& hint)
    : est_(est),
      opt_(est.options()),
      t_(t),
      s_(s),
      scale_(est.class_load_map().scale),
      offset_(est.class_load_map().offset),
      n_step_(t.load(1) - t.load(0)),
      jlo_(static_cast<std::size_t>(std::max(0.0, std::floor(grid_at(t, est.class_load_map(), 0) + 1e-9)))),
      jhi_(static_cast<std::size_t>(
          std::min(static_cast<double>(t.loads() - 1), std::ceil(grid_at(t, est.class_load_map(), kMaxPassengers) - 1e-9)))),
      span_(jhi_ - jlo_ + 1),
      nn_(t.loads()),
      fit_(t, s, noise_floor(opt_), table_prior(prior, est.class_load_map()), opt_.ramp_accel_mps2, table_track(track, est.class_load_map())),
      few_(s.n_avg <= opt_.few_segments),
      // Spectra of few averages scan every kFewCoarseStride-th coarse speed, in step 1 and in step
      // 2b: two Welch averages leave the comb too noisy to rank a coarse cell against its
      // neighbours, and a minimum's refinement (±2 cells, refine_cell) reaches every fine speed
      // between scanned ones. 273.7 → 141.6 coarse rows on estimator_bench's 20 s summaries (fine
      // 352.6 → 354.4); estimator_accuracy 20 s in, MAE 12.47 → 12.44 and 11.51 → 11.58 on two
      // seeds, RMSE 17.09 → 17.15 and 15.05 → 15.04, coverage 94.8 → 94.6 % and 95.0 → 95.3 %
      // (docs/accuracy.md).
      cstep_(few_ ? kFewCoarseStride : 1),
      nv_(speeds_searched(ride_ramps(s.final))),
      nv_start_(nv_),
      // Step 2's load scan every ~40 passengers. (Every 20 before: 8 float evaluations more per
      // candidate, and most candidates stop after their load scan; estimator_accuracy 240 12 gave
      // the same model-known and calibrated tables to the last printed digit, one of
      // estimator_bench's 24 rides moved by 0.6 passengers.)
      jstep_(static_cast<std::size_t>(std::max<long>(1, std::lround(40.0 * scale_ / n_step_)))),
      scratch_(t_scratch) {
  const std::size_t C = SpeedTable::kCoarse;
  nc_ = std::min(t.coarse_speeds(), (nv_ - 1 + C - 1) / C + 1);
  c_end_ = nc_;
  // With a SearchHint the scans (and step 2b's) cover the coarse speeds within
  // EstimatorOptions::hint_speed_cells of its speed, 17 of about 76: the estimates of
  // estimator_accuracy's 6 112 hinted final summaries over four seeds (PAXSENSE_ACCURACY_HINT,
  // decoded and full precision) were the unhinted ones but one, in 30 % fewer kernel rows. A hint
  // far off leaves the best point's deviance far above the model's scatter, and step 2d scans
  // every speed.
  if (hint && opt_.hint_speed_cells > 0 && hint->speed_kmh > 0) {
    const double fi = t.speed_index(hint->speed_kmh / 3.6);
    const long ch = std::clamp<long>(std::lround(fi / static_cast<double>(C)), 0, static_cast<long>(nc_) - 1);
    const long w = static_cast<long>(opt_.hint_speed_cells);
    c_begin_ = static_cast<std::size_t>(std::max<long>(0, ch - w));
    c_end_ = static_cast<std::size_t>(std::min<long>(static_cast<long>(nc_), ch + w + 1));
    fit_.work().hinted = 1;
  } else if (hint && opt_.hint_load_scan && hint->passengers >= 0) {
    // A hint without a speed (from a spectrum of fewer than kHintMinAverages averages, a ride's
    // first interim summary 20 s in; or the car's previous ride, which EstimationService gives a
    // ride's first summary) has its load: step 1 scans at that load alone instead of
    // three fixed ones, and refines that scan's minima. The scan's speed ranking depends on the
    // load it is made at, and the hint's load is nearer the car's than the nearest fixed one on
    // most rides. On estimator_bench's interim spectra 40 s in, 295.7 fine + 336.2 coarse → 193.4 +
    // 177.5 kernel rows. estimator_accuracy 960 0 40 s in, the hint of each ride's 20 s summary
    // (PAXSENSE_ACCURACY_HINT), default seed and seed 7: MAE 5.13 → 5.13 and 5.22 → 5.22, RMSE
    // 6.57 → 6.58 and 6.83 → 6.83, coverage 92.7 → 92.6 % and 92.3 %; of 1 920 rides three ended
    // on a worse fit than without the hint and four on a better one (docs/accuracy.md, "Hints").
    hint_j_ = clamp_j(std::lround(grid_at(t, est.class_load_map(), hint->passengers)));
    fit_.work().load_hinted = 1;
  }
  scratch_.cands.clear();
  scratch_.refined.clear();
  scratch_.modes.clear();
  // scans[r * nc + c]: the r-th load of a scan, coarse speed c (every cstep-th entry of
  // [c_begin, c_end) written by coarse_scans before it is read; only those are read).
  scratch_.scans.resize(3 * nc_);
}

// A whole ride too short to reach a cruise speed at the modelled ramps peaks at a·T/2 (T its
// duration, ride_profile; an interim summary's ride, still accelerating at the end of a short
// spectrum, at a·T): every cruise speed above that gives the same model, the triangular profile.
// The speeds searched end at the first table speed at or above it — beyond, a scan only repeats
// that row (18 % of a short ride's rows on 24 rides of 300–600 m), and its plateau of near-equal
// values, which the level's warm start varies in the last digits, made local minima that took
// refinements from real ones.
std::size_t TableSearch::speeds_searched(int ramps) const {
  const double v_peak = opt_.ramp_accel_mps2 * 1e-3 * static_cast<double>(s_.ride_end_ms - s_.ride_start_ms) / ramps;
  if (s_.cruise_only || !(opt_.ramp_accel_mps2 > 0) || !(v_peak < t_.speed(t_.speeds() - 1))) return t_.speeds();
  return std::max<std::size_t>(3, static_cast<std::size_t>(std::ceil(t_.speed_index(v_peak) - 1e-9)) + 1);
}

std::size_t TableSearch::clamp_i(long i) const { return static_cast<std::size_t>(std::clamp<long>(i, 0, static_cast<long>(nv_) - 1)); }
std::size_t TableSearch::clamp_j(long j) const {
  return static_cast<std::size_t>(std::clamp<long>(j, static_cast<long>(jlo_), static_cast<long>(jhi_)));
}
double TableSearch::in_range(double table_load) const { return std::clamp(to_car(table_load), 0.0, kMaxPassengers); }

void TableSearch::back_to(const Kept& k) {
  fit_.use_ramps(k.ramps), nv_ = k.nv;
  best_ = k.val, best_level_ = k.level, bi_ = k.i, bj_ = k.j;
}

Estimate TableSearch::run() {
  // 1. Coarse speed scans at a light, a middle and a heavy load: the wheel-delay comb pins the
  //    speed; the best two local minima of each scan, each refined on the fine speeds of its
  //    cell, become candidates (a third per scan cost a fifth of the time and gained nothing in
  //    estimator_accuracy: docs/accuracy.md).
  //    With a hint's load and no speed (SearchHint), one scan at that load instead.
  const std::size_t scan_j[3] = {jlo_ + span_ / 6, jlo_ + span_ / 2, jlo_ + 5 * span_ / 6};
  if (hint_j_)
    scan_at_hinted_load(*hint_j_);
  else
    scan_and_refine(scan_j);

  // 2. For each candidate: a load scan, then alternate refinements of the speed and the load on
  //    the fine grid; the candidates are compared by the exact likelihood. Candidates at
  //    different loads compare poorly: every speed is kept, but ordered by value so that the
  //    likeliest are refined first.
  std::vector<Cand>& cands = scratch_.cands;
  bi_ = cands.empty() ? nv_ / 2 : cands[0].i, bj_ = jlo_ + span_ / 2;
  refine_candidates_in_order_from(0);
  // 2a. A hint's load far from where its candidates ended: the three fixed scans as well.
  if (hint_j_ && opt_.load_hint_recheck_passengers > 0 && !cands.empty() &&
      std::fabs(in_range(t_.load(bj_)) - in_range(t_.load(*hint_j_))) > opt_.load_hint_recheck_passengers) {
    ++fit_.work().load_hint_rechecks;
    const std::size_t before = cands.size();
    scan_and_refine(scan_j);
    refine_candidates_in_order_from(before);
  }

  if (!cands.empty()) {
    rescan_at_best_load();  // 2b (whole rides)
    fit_braking();          // 2c (interim summaries)
    wide_search();          // 2d (a poor fit)
  }
  walk();           // 3
  return finish();  // 4
}

void TableSearch::coarse_scans(const std::size_t (&loads)[3]) {
  fit_.restart_coarse3(loads, c_begin_);
  for (std::size_t c = c_begin_; c < c_end_; c += cstep_) {
    double e[3];
    fit_.approx_coarse3(c, loads, e);
    for (std::size_t r = 0; r < 3; ++r) scratch_.scans[r * nc_ + c] = e[r];
  }
}

// A cell of the coarse grid refined on its fine speeds at load j: every fourth fine speed of the
// cell (every eighth over ±2 cells for whole rides, unless `own_cell`), then steps of 2 and 1
// around the best; the result joins the candidates (the same speed found again at another load:
// the better fit of the two is kept). A cell found again by another scan is refined again at that
// scan's load: which of a cell's comb minima fits best depends on the load, and step 2's speed
// descent reaches only ±7 fine speeds. (Refined only once, a calibrated car's 172-passenger ride
// on seed 99 kept the cell's minimum at 83.5 km/h that the light scan found, 25 fine speeds from
// the true 78.2, and the search ended at the 300-passenger bound; the middle scan, which found
// that cell again, refines it to 78.2.)
void TableSearch::refine_cell(std::size_t c, std::size_t j, bool own_cell) {
  auto& refined = scratch_.refined;  // (coarse cell, load) already refined
  if (std::find(refined.begin(), refined.end(), std::pair{c, j}) != refined.end()) return;
  refined.emplace_back(c, j);
  const std::size_t C = SpeedTable::kCoarse;
  Cand best_fine{kInf, c * C, j};
  const bool wide = !s_.cruise_only && !own_cell;
  const long reach = static_cast<long>(C) * (wide ? kCellReachWholeRide : 1);
  long fs = std::max<long>(1, static_cast<long>(C) / (wide ? 2 : 4));
  // (Each next point's rows asked for before the kernel reads this one's: fit.prefetch.)
  fit_.prefetch(clamp_i(static_cast<long>(c * C) - reach), j);
  fit_.restart(clamp_i(static_cast<long>(c * C) - reach), j);
  for (long d = -reach; d <= reach; d += fs) {
    const std::size_t i = clamp_i(static_cast<long>(c * C) + d);
    if (d + fs <= reach) fit_.prefetch(clamp_i(static_cast<long>(c * C) + d + fs), j);
    const double e = fit_.approx(i, j);
    if (e < best_fine.val) best_fine = {e, i, j};
  }
  // Spectra of few averages (at most EstimatorOptions::few_segments, a ride's first interim
  // summary) keep the cell's best point on that first step: their comb pins no speed to a fine
  // step, and the candidate's own descent (step 2: speed steps 4, 2, 1) halves from there. 38 of
  // 441 fine rows on estimator_bench's 20 s summaries; estimator_accuracy 20 s in, MAE 12.57 →
  // 12.47 and 11.50 → 11.49 on two seeds, coverage within 0.1 point (docs/accuracy.md).
  const long last_fs = few_ ? fs : 1;
  while (fs > last_fs) {
    fs /= 2;
    const std::size_t i0 = best_fine.i;
    fit_.prefetch(clamp_i(static_cast<long>(i0) - fs), j), fit_.prefetch(clamp_i(static_cast<long>(i0) + fs), j);
    for (long d : {-fs, fs}) {
      const std::size_t i = clamp_i(static_cast<long>(i0) + d);
      const double e = fit_.approx(i, j);
      if (e < best_fine.val) best_fine = {e, i, j};
    }
  }
  auto& cands = scratch_.cands;
  auto dup = std::find_if(cands.begin(), cands.end(), [&](const Cand& k) { return k.i + 2 >= best_fine.i && k.i <= best_fine.i + 2; });
  if (dup == cands.end()) {
    cands.push_back(best_fine);
  } else if (best_fine.val < dup->val) {
    *dup = best_fine;
  }
}

// The best local minima of a coarse scan into scratch_.minima, best first: as many as any use of
// them reads (kMinimaUsed), ordered as a sort of all of them would order them (by value, then
// speed), kept in order as the scan is read. (A scan's comb has dozens; collecting and sorting
// them all took 1.4 % of an upload's instructions.)
void TableSearch::find_minima(const double* scan) {
  constexpr std::size_t kMinimaUsed = std::max(kMinimaPerScan, kMinimaPerScanWholeRide);
  auto& minima = scratch_.minima;
  minima.clear();
  for (std::size_t c = c_begin_; c < c_end_; c += cstep_) {
    if (!((c == c_begin_ || scan[c] <= scan[c - cstep_]) && (c + cstep_ >= c_end_ || scan[c] <= scan[c + cstep_]))) continue;
    const std::pair<double, std::size_t> m{scan[c], c};
    if (minima.size() == kMinimaUsed) {
      if (!(m < minima.back())) continue;
      minima.pop_back();
    }
    minima.insert(std::upper_bound(minima.begin(), minima.end(), m), m);  // (kept in order: at most kMinimaUsed)
  }
}

// A coarse scan's best minima (find_minima) refined into candidates at load j: two, and for whole
// rides up to kMinimaPerScanWholeRide while within kExtraMinimumWithin of the best.
void TableSearch::refine_scan_minima(const double* scan, std::size_t j) {
  find_minima(scan);
  const auto& minima = scratch_.minima;
  for (std::size_t m = 0; m < minima.size() && m < (s_.cruise_only ? kMinimaPerScan : kMinimaPerScanWholeRide); ++m) {
    if (m >= kMinimaPerScan && minima[m].first > minima[0].first + kExtraMinimumWithin) break;
    refine_cell(minima[m].second, j);
  }
}

// Three coarse scans (coarse_scans) and their best minima refined into candidates.
void TableSearch::scan_and_refine(const std::size_t (&loads)[3]) {
  coarse_scans(loads);
  for (std::size_t r = 0; r < 3; ++r) refine_scan_minima(&scratch_.scans[r * nc_], loads[r]);
}

// One coarse scan at load j (the hint's) and its best minima refined into candidates, as
// scan_and_refine does for each of its three.
void TableSearch::scan_at_hinted_load(std::size_t j) {
  std::vector<double>& scan = scratch_.scans;
  fit_.restart(c_begin_, j, true);
  for (std::size_t c = c_begin_; c < c_end_; c += cstep_) scan[c] = fit_.approx(c, j, true);
  refine_scan_minima(scan.data(), j);
}

// One candidate refined: its load scan, halving descents, then the exact likelihood at the point
// they end at, which joins the modes and becomes the best point when it is better.
void TableSearch::refine_candidate(const Cand& cand) {
  std::size_t i = cand.i, j = jlo_;
  double val = kInf;
  // Spectra of few averages (at most EstimatorOptions::few_segments, a ride's first interim
  // summary) skip the load scan: their profile over the load is one wide basin (intervals 40–60
  // passengers wide), which the load's halving steps, from half the span, find from the
  // candidate's own scan load. 50 of 403 fine rows on estimator_bench's 20 s summaries;
  // estimator_accuracy 20 s in, MAE 12.47 → 12.47 and 11.49 → 11.51 on two seeds, coverage 94.6 →
  // 94.8 % and 95.0 % (docs/accuracy.md).
  if (few_) {
    j = cand.j;
    fit_.prefetch(i, j);
    fit_.restart(i, j);
    val = fit_.approx(i, j);
  } else {
    fit_.prefetch(i, jlo_);
    fit_.restart(i, jlo_);
    for (std::size_t jj = jlo_; jj <= jhi_; jj += jstep_) {
      if (jj + jstep_ <= jhi_) fit_.prefetch(i, jj + jstep_);
      const double e = fit_.approx(i, jj);
      if (e < val) val = e, j = jj;
    }
  }
  // A candidate whose load scan is already far behind the best refined one (e^-100 in
  // likelihood) is not refined.
  if (val > best_ + 100.0) return;
  // Rounds of halving steps along the speed, then the load, from the best point so far (val is
  // −ℓ there): first 4, 2, 1 speeds and S, S/2, …, 1 loads (S the largest power of two ≤ the load
  // scan's step, so that ±(2S − 1) covers the scan's cell), then 2, 1 on both. (Without the scan,
  // S the largest power of two ≤ half the span.)
  const long s_load = static_cast<long>(
      std::bit_floor(static_cast<unsigned long>(few_ ? std::max<std::size_t>(1, span_ / 2) : jstep_)));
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
  const auto ci = [this](long ii) { return clamp_i(ii); };
  const auto cj = [this](long jj) { return clamp_j(jj); };
  for (int round = 0; round < 3; ++round) {
    const std::size_t i0 = i, j0 = j;
    descend(&i, round == 0 ? 4 : 2, ci, [&](std::size_t ii) { return fit_.approx(ii, j); }, [&](std::size_t ii) { fit_.prefetch(ii, j); });
    descend(&j, round == 0 ? s_load : 2, cj, [&](std::size_t jj) { return fit_.approx(i, jj); }, [&](std::size_t jj) { fit_.prefetch(i, jj); });
    if (i == i0 && j == j0) break;
  }
  double level = 0;
  val = fit_.exact(i, j, &level);
  scratch_.modes.emplace_back(val, in_range(t_.load(j)));
  if (val < best_) best_ = val, bi_ = i, bj_ = j, best_level_ = level;
}

// The candidates from the first-th on refined (refine_candidate), in their order.
void TableSearch::refine_candidates_from(std::size_t first) {
  for (std::size_t k = first; k < scratch_.cands.size(); ++k) refine_candidate(scratch_.cands[k]);
}

void TableSearch::refine_candidates_in_order_from(std::size_t first) {
  auto& cands = scratch_.cands;
  std::sort(cands.begin() + static_cast<std::ptrdiff_t>(first), cands.end(), [](const Cand& x, const Cand& y) { return x.val < y.val; });
  refine_candidates_from(first);
}

}  // namespace detail

Estimate Estimator::estimate_table(const PsdSummary& s, const std::optional<Prior>& prior, const std::optional<TrackPrior>& track,
                                   const std::optional<SearchHint>& hint) const {
  const auto table = table_for(s);  // held for the search
  return detail::TableSearch(*this, *table, s, prior, track, hint).run();
}

}  // namespace paxsense::estimate
