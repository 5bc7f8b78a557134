#pragma once
// The table search (EstimatorOptions::Search::kTable, the shipped one) of one summary: −ℓ on a
// SpeedTable's grid in float kernels (TableFit, table_fit.hpp), in steps —
//   1. coarse speed scans at three loads (with a SearchHint's load and no speed: one, at that
//      load), their best minima refined on the fine speeds of their cell into candidates
//      (table_search.cpp);
//   2. each candidate refined by a load scan and halving descents, compared by the exact
//      likelihood (table_search.cpp);
//   2a. a hint's load far from where its candidates ended: the three scans of step 1 too
//      (table_search.cpp);
//   2b. whole rides: a coarse scan again at the best load (table_search_models.cpp);
//   2c. interim summaries: the ride fitted as already braking too, the likelier model kept
//      (table_search_models.cpp);
//   2d. a best fit far worse than the model's scatter: scans at nine loads (table_search_models.cpp);
//   3. the exact likelihood profiled over speed, walked over loads from the best point to the
//      interval's threshold (table_search_profile.cpp);
//   4. the estimate at the profile's vertex, the interval at its crossings (table_search_profile.cpp).
// Internal to common/estimate: Estimator::estimate_table makes one per estimate and runs it. Its
// three translation units are built with the same flags (-O3, common/CMakeLists.txt), so that
// TableFit's calls inline into their loops. One object per estimate and thread; its buffers are
// the thread's (SearchScratch), reused by the next estimate. Throws EstimateError as TableFit does.

#include <cstddef>
#include <optional>
#include <utility>
#include <vector>

#include "common/estimate/estimator.hpp"
#include "common/estimate/search_terms.hpp"
#include "common/estimate/speed_table.hpp"
#include "common/estimate/table_fit.hpp"

namespace paxsense::estimate::detail {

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

class TableSearch {
 public:
  // The search of s on table t for est's car (est.class_load_map(): the car's loads among the
  // table's); est, t and s must outlive it. The priors are in the car's terms; the search maps
  // them to the table's.
  TableSearch(const Estimator& est, const SpeedTable& t, const PsdSummary& s, const std::optional<Prior>& prior,
              const std::optional<TrackPrior>& track, const std::optional<SearchHint>& hint);
  TableSearch(const TableSearch&) = delete;
  TableSearch& operator=(const TableSearch&) = delete;
  // Steps 1–4; once per object.
  Estimate run();

 private:
  // Coarse scan minima refined into candidates, per scan (steps 1 and 2b; whole rides' first
  // scans one more in a near tie, table_search.cpp).
  static constexpr std::size_t kMinimaPerScan = 2;
  // A minimum after the best refined only when its coarse −ℓ is within this of the scan's best.
  static constexpr double kExtraMinimumWithin = 20.0;
  // The best point so far with the model it is of (its ramps and speeds searched): steps 2c and
  // 2d search another model and go back to this one unless that found a better point.
  struct Kept {
    double val, level;
    std::size_t i, j, nv;
    int ramps;
  };

  // The number of table speeds a whole ride of `ramps` ramps can reach (all for a cruise).
  std::size_t speeds_searched(int ramps) const;
  std::size_t clamp_i(long i) const;
  std::size_t clamp_j(long j) const;
  // A table load as the car's passengers (in_range: within 0 … kMaxPassengers).
  double to_car(double table_load) const { return (table_load - offset_) / scale_; }
  double in_range(double table_load) const;
  Kept keep() const { return Kept{best_, best_level_, bi_, bj_, nv_, fit_.ramps()}; }
  void back_to(const Kept& k);

  // Step 1 (table_search.cpp).
  void coarse_scans(const std::size_t (&loads)[3]);
  void refine_cell(std::size_t c, std::size_t j, bool own_cell = false);
  void find_minima(const double* scan);
  void refine_scan_minima(const double* scan, std::size_t j);
  void scan_and_refine(const std::size_t (&loads)[3]);
  void scan_at_hinted_load(std::size_t j);
  // Step 2 (table_search.cpp).
  void refine_candidate(const Cand& cand);
  void refine_candidates_from(std::size_t first);
  void refine_candidates_in_order_from(std::size_t first);  // … those from `first` sorted by value first
  // Steps 2b, 2c, 2d (table_search_models.cpp).
  void rescan_at_best_load();
  void fit_braking();
  void wide_search();
  // Steps 3 and 4 (table_search_profile.cpp).
  const Point& profile(std::size_t j, double log_level);
  long next(long j, int dir) const;
  double start_at(long j, int dir) const;
  void walk();
  double crossing(int dir, double level_at) const;
  Estimate finish();

  const Estimator& est_;
  const EstimatorOptions& opt_;
  const SpeedTable& t_;
  const PsdSummary& s_;
  // The search runs in the table's loads n' = scale·n + offset (the identity on the car's own
  // table, the class car's loads for a calibrated car on its class's table) over the grid points
  // jlo … jhi: the last at or below 0 passengers of the car, the first at or above kMaxPassengers.
  const double scale_, offset_, n_step_;
  const std::size_t jlo_, jhi_, span_, nn_;
  TableFit fit_;
  // Spectra of few averages (at most EstimatorOptions::few_segments, a ride's first interim
  // summary) take the search's shortcuts: in steps 1, 2, 2b and 3.
  const bool few_;
  const std::size_t cstep_;  // every cstep-th coarse speed scanned (step 1)
  std::size_t nv_;           // the speeds searched: [0, nv)
  // The speeds of the summary's own model (an interim summary's: the ride so far), which step
  // 2d's wide search goes back to after a braking fit was kept.
  const std::size_t nv_start_;
  std::size_t nc_;           // the coarse speeds up to the first at or above the last speed searched
  std::size_t c_begin_ = 0, c_end_ = 0;  // the coarse speeds the scans cover
  std::optional<std::size_t> hint_j_;    // a hint's load, when step 1 scans at it alone
  const std::size_t jstep_;              // step 2's load scan, in grid loads
  SearchScratch& scratch_;
  // Steps 1–2d: the best point (exact −ℓ, its level) and whether step 2c kept the braking fit.
  double best_ = kInf, best_level_ = 1;
  std::size_t bi_ = 0, bj_ = 0;
  bool braking_kept_ = false;
  // Step 3: the walk's state (its loads lo … hi, the best profiled load jm, the stride, the
  // speed the next profile starts from) and the interval's threshold and inflation.
  long lo_ = 0, hi_ = 0, stride_ = 1;
  std::size_t jm_ = 0, ridge_ = 0;
  double threshold_ = 0, cal_sd_ = 0;
  Inflation inflation_{};
};

}  // namespace paxsense::estimate::detail
