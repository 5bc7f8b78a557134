// estimator_accuracy's settings: the PAXSENSE_ACCURACY_* environment (listed at the top of
// estimator_accuracy.cpp) read once, before any ride is simulated.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>

#include "common/estimate/estimator.hpp"

namespace paxsense::bench {

struct AccuracySettings {
  double fleet_accel = 1.0;              // the simulated fleet's traction and braking, m/s² (FLEET_ACCEL)
  estimate::EstimatorOptions options;    // the estimators' (SERVICE_ACCEL, WIDE_SEARCH_DEVIANCE, FEW_SEGMENTS_FACTOR, …)
  std::size_t min_cruise_segments = 0;   // the summariser's shortest cruise spectrum, 0: its default (MIN_CRUISE_SEGMENTS)
  // INTERIM=S: each ride estimated from its first interim summary, the ride so far S seconds after
  // it started (SummarizerOptions::interim_every_s), as signage shows it during the ride, instead
  // of its final summary; the conditions are still the whole ride's. 0: final summaries.
  double interim_s = 0;
  // INTERIM_AS_FINAL=1 with it: those summaries marked final, so that the estimator models them as
  // finished rides (both ramps), as it did before 2026-12-24 (last).
  bool interim_as_final = false;
  // HINT=1: each summary estimated after the ride's interim summaries before it, each with the
  // hint of the estimate before (SearchHint), as EstimationService does.
  bool hint = false;
  // PREVIOUS_LOAD=D: the ride's first summary estimated (with HINT=1 the first of its chain; else
  // the one the tables are of, as the server estimates a ride whose earlier summaries came in the
  // same upload, from an agent that was offline) with the prior and the load
  // hint the car's previous ride's final estimate gives it on the server (Prior, SearchHint
  // without a speed): that estimate is the ride's true load changed at the stop by a uniform draw
  // within ±D passengers, held to 0–250; "any": a load drawn uniformly from 0–250, unrelated to
  // the ride's. previous_load_change < 0: neither. NO_LOAD_SCAN=1 has the estimators ignore load
  // hints (EstimatorOptions::hint_load_scan false): the prior alone.
  double previous_load_change = -1;
  bool previous_load_any = false;
  bool gaussian = false;  // SPECTRA=gaussian (gaussian_spectrum.hpp)

  // The reference: the exact search with the same options.
  estimate::EstimatorOptions exact_options() const;
  // The bounds' estimator: the true car with the fleet's own ramps.
  estimate::EstimatorOptions truth_options() const;
};

// The interval of the interim summaries a ride's hints come from (HINT=1), seconds.
inline constexpr double kHintInterimS = 20;

// The previous ride's estimate (PREVIOUS_LOAD) for a ride of true load n, drawn from the ride's
// own generator (seeded by sim_seed, so that the rides are the same with and without it); nullopt
// without PREVIOUS_LOAD.
std::optional<double> previous_ride_load(const AccuracySettings& settings, int n, std::uint64_t sim_seed);

// Reads the environment, printing a line for each interim, mode and hint setting it takes (the
// fleet's rate, the shortest cruise spectrum and the Gaussian spectra are printed by the
// benchmark's own heading); nullopt, after one line on standard error, when a value is not one
// the variable takes.
std::optional<AccuracySettings> settings_from_environment();

}  // namespace paxsense::bench
