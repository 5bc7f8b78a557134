// The table search's second looks (table_search.hpp): step 2b, a whole ride's coarse scan again
// at the best load; step 2c, an interim summary fitted as already braking; step 2d, a wide search
// when the best fit is far worse than the model's own scatter.
#include <algorithm>
#include <cmath>
#include <cstddef>

#include "common/estimate/table_search.hpp"

namespace paxsense::estimate::detail {

// 2b. Whole rides: a coarse speed scan again at the best load found. A scan load far from the
//     true load can rank the true speed's minimum low in a whole ride's blurred comb (an empty
//     car's whole ride scanned at 50 passengers put its speed third, 94 behind, and the search
//     ended at 33 passengers and 71 km/h for 6 at 82; at the fitted 32 passengers that speed
//     scanned best). Its best minimum, and the second when within kExtraMinimumWithin of it, are
//     refined when no candidate's speed lies in their cell (refining the second always cost 33
//     more fine kernel rows per estimate on estimator_bench, for the same tables in
//     estimator_accuracy on four seeds), and only within their cell: a wider refinement can
//     wander off to a neighbouring minimum, as one of the first scans' did (refined at 150
//     passengers, the cell at 87 km/h gave 75 km/h, and 179 passengers at 85 km/h ended at 198 at
//     97 km/h). Cruise spectra, whose comb is sharp, showed no such miss in estimator_accuracy
//     (dMAE_s of the long cruises −0.01 to +0.01), and the scan would cost them a sixth more
//     kernel work.
void TableSearch::rescan_at_best_load() {
  if (s_.cruise_only || (hint_j_ && bj_ == *hint_j_)) return;  // (that scan made already in step 1)
  const std::size_t C = SpeedTable::kCoarse;
  const std::size_t scan_load = bj_;
  std::vector<double>& again = scratch_.scans;  // reuses the first row
  fit_.restart(c_begin_, scan_load, true);
  for (std::size_t c = c_begin_; c < c_end_; c += cstep_) again[c] = fit_.approx(c, scan_load, true);
  find_minima(again.data());
  auto& cands = scratch_.cands;
  const auto& minima = scratch_.minima;
  const std::size_t before = cands.size();
  for (std::size_t m = 0; m < minima.size() && m < kMinimaPerScan; ++m) {
    if (m > 0 && minima[m].first > minima[0].first + kExtraMinimumWithin) break;
    const std::size_t c = minima[m].second;
    const bool covered = std::any_of(cands.begin(), cands.end(), [&](const Cand& k) { return k.i + C / 2 >= c * C && k.i <= c * C + C / 2; });
    if (covered) continue;
    std::erase_if(scratch_.refined, [&](const auto& r) { return r.first == c; });
    refine_cell(c, scan_load, true);
  }
  refine_candidates_from(before);
}

// 2c. An interim summary's whole-ride spectrum is of the ride so far, modelled with its traction
//     ramp only; a short ride may already be braking when it is sent (60 s into the benchmark's
//     rides, 21 of 902 interim spectra were of the whole ride so far, all of rides of at most
//     1 214 m, braking by then: MAE 7.2 passengers and 71 % coverage as the ride so far, 4.4 and
//     91 % as finished rides). With EstimatorOptions::interim_braking_model the braking ride is
//     fitted too: a candidate's load scan and descents from the best point, whose speed the comb
//     has pinned for either model, and the likelier model is kept. The other model's mode stays
//     among the modes, so that the interval takes in both when they fit alike (widen_to_modes).
void TableSearch::fit_braking() {
  if (!opt_.interim_braking_model || fit_.ramps() != 1) return;
  ++fit_.work().braking_searches;
  const Kept one = keep();
  fit_.use_ramps(2);
  best_ = kInf;
  const std::size_t nv_braking = speeds_searched(2);  // the braking ride's speeds, to its peak a·T/2
  // From the best point's load, and its speed or the braking ride's peak speed (the last of
  // nv_braking) where that is lower: above the peak every speed gives the peak's rows again, so a
  // descent started there stays at the peak. 20 s in (peak 36 km/h, the ride so far's fit mostly
  // faster) estimator_accuracy 960 0, default seed and seed 7: MAE 12.48 → 12.45 and 11.57 →
  // 11.49, RMSE 17.19 → 17.15 and 15.03 → 14.95, coverage 94.7 and 95.3 % as before; the braking
  // fit kept in 245 of 960 for 212 (docs/accuracy.md).
  refine_candidate(Cand{0.0, std::min(bi_, nv_braking - 1), bj_});
  if (!(best_ < one.val)) {
    back_to(one);
  } else {
    // The braking ride's speeds end at its triangular peak a·T/2 (those above give its rows
    // again), so that the profile and the speed reported stay within it.
    nv_ = std::min(nv_, nv_braking);
    bi_ = std::min(bi_, nv_ - 1);
    braking_kept_ = true;
  }
}

// 2d. A fit far worse than the model's own scatter means the scans missed the optimum: the
//     deviance of the best point, 2(−ℓ − −ℓ of the saturated model P = E), is about one per bin
//     when the model holds (cruise spectra of estimator_accuracy: median 1.05 per bin, at most
//     1.78 over 1 776 estimates; whole-ride spectra median 1.65, at most 4.05 of 144). Above
//     EstimatorOptions::wide_search_deviance per bin, coarse scans at nine loads from 0 to the
//     bound (every eighth of the span) refine their minima as the first scans' were, and the
//     candidates are compared again (in the model 2c kept). The misses it finds: near-empty cars
//     whose true speed none of the three first scans ranked among its best minima (on seed
//     4242's 3 840 rides, 5 passengers at 89 km/h estimated as 63.6 at 38 km/h, −ℓ 1 117 above
//     the optimum; deviance 23 per bin).
void TableSearch::wide_search() {
  if (!(opt_.wide_search_deviance > 0) ||
      !(fit_.deviance(best_, bj_, std::log(best_level_)) > opt_.wide_search_deviance * static_cast<double>(t_.bins())))
    return;
  ++fit_.work().wide_searches;
  // A braking fit kept (step 2c) over a poor fit of the ride so far: the wide search is of the
  // ride so far, whose speeds reach past the braking peak a·T/2 where a braking fit cannot, and
  // the better of its best and the braking fit's is kept. (Searched in the braking model instead,
  // a ride of 2 passengers at 84 km/h stayed at 30.3 at 65.6 km/h 40 s in; 40 s in on three seeds
  // MAE 5.15 → 5.13, 5.23 → 5.22, 5.38 → 5.33, docs/accuracy.md.)
  const Kept braking = keep();
  if (braking_kept_) fit_.use_ramps(1), nv_ = nv_start_;
  c_begin_ = 0, c_end_ = nc_;
  const std::size_t before = scratch_.cands.size();
  for (std::size_t g = 0; g < 3; ++g) {
    const std::size_t loads[3] = {jlo_ + span_ * g / 8, jlo_ + span_ * (g + 3) / 8, jlo_ + std::min(span_ - 1, span_ * (g + 6) / 8)};
    scan_and_refine(loads);
  }
  refine_candidates_from(before);
  if (braking_kept_ && !(best_ < braking.val)) back_to(braking);
}

}  // namespace paxsense::estimate::detail
