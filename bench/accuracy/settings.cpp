#include "accuracy/settings.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <utility>

namespace paxsense::bench {

estimate::EstimatorOptions AccuracySettings::exact_options() const {
  estimate::EstimatorOptions o = options;
  o.search = estimate::EstimatorOptions::Search::kExact;
  return o;
}

estimate::EstimatorOptions AccuracySettings::truth_options() const {
  estimate::EstimatorOptions o = options;
  o.ramp_accel_mps2 = fleet_accel;
  return o;
}

namespace {
bool flag_set(const char* name) {
  const char* f = std::getenv(name);
  return f && std::string(f) == "1";
}

// A number from the environment within [lo, hi]; false (after saying so) when it is not one.
bool env_number(const char* name, double lo, double hi, const char* range, double* out) {
  const char* v = std::getenv(name);
  if (!v || !*v) return true;
  char* end = nullptr;
  const double d = std::strtod(v, &end);
  if (*end || !(d >= lo && d <= hi)) {
    std::fprintf(stderr, "estimator_accuracy: %s must be %s\n", name, range);
    return false;
  }
  *out = d;
  return true;
}
}  // namespace

std::optional<double> previous_ride_load(const AccuracySettings& settings, int n, std::uint64_t sim_seed) {
  if (settings.previous_load_change < 0) return std::nullopt;
  std::mt19937_64 own(sim_seed ^ 0xbb67ae8584caa73bULL);
  std::uniform_real_distribution<double> U(0, 1);
  const double load = settings.previous_load_any ? 250 * U(own) : n + settings.previous_load_change * (2 * U(own) - 1);
  return std::clamp(load, 0.0, 250.0);
}

std::optional<AccuracySettings> settings_from_environment() {
  AccuracySettings s;
  for (const auto& [name, value] : {std::pair{"PAXSENSE_ACCURACY_FLEET_ACCEL", &s.fleet_accel}, std::pair{"PAXSENSE_ACCURACY_SERVICE_ACCEL", &s.options.ramp_accel_mps2}})
    if (const char* v = std::getenv(name); v && *v) {
      char* end = nullptr;
      *value = std::strtod(v, &end);
      const auto problem = estimate::service_accel_problem(*value);
      if (*end || problem) {
        std::fprintf(stderr, "estimator_accuracy: %s %s\n", name, problem ? problem->c_str() : "must be a number (m/s^2)");
        return std::nullopt;
      }
    }
  if (!env_number("PAXSENSE_ACCURACY_INTERIM", 10, 600, "10-600 (seconds into the ride)", &s.interim_s) ||
      !env_number("PAXSENSE_ACCURACY_WIDE_SEARCH_DEVIANCE", 0, 1000, "0-1000 (per bin; 0: no wide search)", &s.options.wide_search_deviance) ||
      !env_number("PAXSENSE_ACCURACY_LOAD_HINT_RECHECK", 0, 300, "0-300 (passengers; 0: never)", &s.options.load_hint_recheck_passengers) ||
      !env_number("PAXSENSE_ACCURACY_FEW_SEGMENTS_FACTOR", 0.1, 100, "0.1-100", &s.options.interval_few_segments_factor))
    return std::nullopt;
  if (s.interim_s > 0) {
    std::printf("interim summaries: each ride estimated from the ride so far %.0f s after it started (PAXSENSE_ACCURACY_INTERIM)\n", s.interim_s);
    if (flag_set("PAXSENSE_ACCURACY_INTERIM_AS_FINAL")) {
      s.interim_as_final = true;
      std::printf("  each marked final: modelled as a finished ride, both ramps (PAXSENSE_ACCURACY_INTERIM_AS_FINAL)\n");
    }
    if (flag_set("PAXSENSE_ACCURACY_INTERIM_ONE_MODEL")) {
      s.options.interim_braking_model = false;
      std::printf("  whole-ride spectra modelled as the ride so far only, not as a braking ride too (PAXSENSE_ACCURACY_INTERIM_ONE_MODEL)\n");
    }
  }
  if (flag_set("PAXSENSE_ACCURACY_BEST_MODE")) {
    s.options.average_speed_modes = false;
    std::printf("point estimates: the best speed mode's load, not averaged over the modes (PAXSENSE_ACCURACY_BEST_MODE)\n");
  }
  if (flag_set("PAXSENSE_ACCURACY_HINT")) {
    if (s.interim_s > 0 && std::fmod(s.interim_s, kHintInterimS) != 0) {
      std::fprintf(stderr, "estimator_accuracy: with PAXSENSE_ACCURACY_HINT, PAXSENSE_ACCURACY_INTERIM must be a multiple of 20 s\n");
      return std::nullopt;
    }
    s.hint = true;
    std::printf("hints: each summary estimated after the ride's interim summaries before it (every 20 s), each with the hint of the one before "
                "(PAXSENSE_ACCURACY_HINT)\n");
  }
  if (const char* v = std::getenv("PAXSENSE_ACCURACY_PREVIOUS_LOAD"); v && *v) {
    if (std::string(v) == "any") {
      s.previous_load_any = true;
      s.previous_load_change = 250;
      std::printf("  each ride's first summary estimated (without PAXSENSE_ACCURACY_HINT: the one the tables are of) with the prior and load hint of a previous ride's estimate drawn from 0-250, unrelated to the ride's load (PAXSENSE_ACCURACY_PREVIOUS_LOAD)\n");
    } else {
      if (!env_number("PAXSENSE_ACCURACY_PREVIOUS_LOAD", 0, 250, "0-250 (passengers) or 'any'", &s.previous_load_change)) return std::nullopt;
      std::printf("  each ride's first summary estimated (without PAXSENSE_ACCURACY_HINT: the one the tables are of) with the prior and load hint of a previous ride's estimate: the true load changed by up to +-%.0f passengers "
                  "(PAXSENSE_ACCURACY_PREVIOUS_LOAD)\n", s.previous_load_change);
    }
  }
  if (flag_set("PAXSENSE_ACCURACY_NO_LOAD_SCAN")) {
    s.options.hint_load_scan = false;
    std::printf("load hints ignored: the first coarse scans at the fixed loads (PAXSENSE_ACCURACY_NO_LOAD_SCAN)\n");
  }
  if (const char* v = std::getenv("PAXSENSE_ACCURACY_MIN_CRUISE_SEGMENTS"); v && *v) {
    char* end = nullptr;
    const long n = std::strtol(v, &end, 10);
    if (*end || n < 1 || n > 1000) {
      std::fprintf(stderr, "estimator_accuracy: PAXSENSE_ACCURACY_MIN_CRUISE_SEGMENTS must be 1-1000\n");
      return std::nullopt;
    }
    s.min_cruise_segments = static_cast<std::size_t>(n);
  }
  if (const char* spectra = std::getenv("PAXSENSE_ACCURACY_SPECTRA"); spectra && *spectra) {
    if (std::string(spectra) != "gaussian") {
      std::fprintf(stderr, "estimator_accuracy: PAXSENSE_ACCURACY_SPECTRA must be 'gaussian' or unset\n");
      return std::nullopt;
    }
    s.gaussian = true;
  }
  return s;
}

}  // namespace paxsense::bench
