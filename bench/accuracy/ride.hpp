// One benchmark ride: its conditions and truth, what the estimators made of it and its bounds
// (a row of estimator_accuracy's tables), and the simulation of its summaries.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "accuracy/settings.hpp"
#include "common/estimate/calibration.hpp"
#include "common/vehicle/car_class.hpp"
#include "common/summary/summary.hpp"

namespace paxsense::bench {

struct Row {
  int n;
  double kmh, length, x, cruise_s;
  int track;
  bool air;
  bool cruise_only;  // the summary's spectrum is of the cruise (else of the whole ride, ramps included)
  // The estimate from the decoded summary, its interval, the same from full precision and by the
  // exact search; the bounds (bounds.hpp: crb, sandwich, correlated, model, whittle_model).
  double est, lo, hi, est_full, est_exact, crb_sd, sb_sd, cb_sd, cbm_sd, speed_est, sbm_sd;
  double deviance_per_bin;  // Estimate::deviance_per_bin of the estimate from the decoded summary
  std::uint32_t k;
  std::uint64_t track_seed, sim_seed;  // to simulate the ride again
  // A calibrated car's row: the car's true mass offset and stiffness scale, and its calibration.
  bool calibrated;
  double true_dm, true_es;
  estimate::Calibration cal;
};

// Simulates one ride of `real` (its track and simulator seeds in r, its conditions; sets
// r.cruise_s) and returns its summary (full precision) and cruise speed, or false (after a line
// saying why) when the segmenter did not find exactly one ride, or the ride was over before the
// interim summary asked for (settings.interim_s). With `interims`, the ride's interim summaries
// too, every kHintInterimS: those before its final summary, or with settings.interim_s those
// before the one returned.
bool simulate(const AccuracySettings& settings, const CarClass& real, Row& r, PsdSummary* full, double* cruise_mps,
              std::vector<PsdSummary>* interims = nullptr);

// The i-th test ride's conditions: load 0–250, cruise 30–90 km/h, 600–3000 m, FRA class 3–6;
// odd rides above the bogie (bogie_x), the springs alternating in pairs.
Row random_row(std::mt19937_64& rng, int i, double bogie_x);

}  // namespace paxsense::bench
