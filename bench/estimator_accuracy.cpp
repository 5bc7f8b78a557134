// Accuracy of the estimator on simulated rides it has never seen, against the Cramér–Rao bound
// of its own likelihood. Prints tables; asserts nothing. Usage: estimator_accuracy [RIDES=960] [CARS=12] [LABELLED=10] [SEED]
// (960 rides, about 5 minutes: the tables' conditions hold 200-350 rides each. At 240 rides,
// 50-90 per condition, a condition whose intervals cover exactly 95 % shows a coverage outside
// 90-98 % with a probability of 10-30 %, so that in most runs some condition would:
// docs/accuracy.md.)
//
// Environment: PAXSENSE_ACCURACY_ROWS=FILE also writes every ride of both tables to FILE as CSV;
// PAXSENSE_ACCURACY_SPECTRA=gaussian replaces each cruise spectrum's band by the Welch average of
// a Gaussian process with exactly the model's spectrum (below, gaussian_spectrum): the estimator
// on data that differ from its model in nothing but their randomness;
// PAXSENSE_ACCURACY_FLEET_ACCEL=A simulates every ride with traction and braking at A m/s² (the
// simulator's default 1.0 otherwise), and PAXSENSE_ACCURACY_SERVICE_ACCEL=B tells the estimators
// B (EstimatorOptions::ramp_accel_mps2, paxsense-server --service-accel; 1.0 otherwise): a fleet
// that brakes otherwise than the estimator assumes; the bounds stay those of the true ramps;
// PAXSENSE_ACCURACY_MIN_CRUISE_SEGMENTS=N summarises with N (SummarizerOptions::
// min_cruise_segments, 3 otherwise): the shortest cruise that gets a spectrum of its own;
// PAXSENSE_ACCURACY_WIDE_SEARCH_DEVIANCE=D sets EstimatorOptions::wide_search_deviance (3.0
// otherwise; 0: the table search never searches wider); PAXSENSE_ACCURACY_INTERIM=S estimates
// each ride from the ride so far S seconds after it started (its first interim summary), and
// PAXSENSE_ACCURACY_INTERIM_AS_FINAL=1 with it models those as finished rides (the earlier model),
// PAXSENSE_ACCURACY_INTERIM_ONE_MODEL=1 as the ride so far only (EstimatorOptions::
// interim_braking_model false); PAXSENSE_ACCURACY_HINT=1 estimates each ride as the server does
// its uploads: its interim summaries every 20 s in turn, each with the hint of the estimate
// before it (estimate::search_hint), and the final summary with the last one's (the tables are
// the final summaries' as without it; the hints' cost in kernel rows is printed at the end); with
// PAXSENSE_ACCURACY_INTERIM=S (a multiple of 20) the interim summary at S s so, after those before it;
// PAXSENSE_ACCURACY_PREVIOUS_LOAD=D gives each ride's first summary estimated (without HINT the
// one the tables are of) the prior and the load hint of the car's previous ride's final
// estimate, as the server does: the true load changed by a uniform draw within ±D passengers
// ("any": a load drawn from 0-250, unrelated to the ride's);
// PAXSENSE_ACCURACY_NO_LOAD_SCAN=1 has the estimators ignore load hints (the prior alone), and
// PAXSENSE_ACCURACY_LOAD_HINT_RECHECK=P sets EstimatorOptions::load_hint_recheck_passengers.
// PAXSENSE_ACCURACY_BEST_MODE=1 reports the best speed mode's load as the estimate
// (EstimatorOptions::average_speed_modes false) instead of the modes' tempered average.
//
// Rides: loads 0–250, cruise 30–90 km/h (not told to the estimator), FRA classes 3–6, lengths
// 600–3000 m, sensor at the centre or above a bogie, steel or air springs, 150 µg/√Hz noise and
// 16-bit quantisation. The car model is the class itself (no calibration step: every simulated
// car is exactly its class). Each ride is estimated twice: from the decoded wire summary (what
// the server sees) and from the full-precision PSD (the cost of compression).
//
// The pieces are in bench/accuracy/: settings.hpp (the environment above), ride.hpp (a ride's
// row and its simulation), bounds.hpp (the Cramér–Rao bounds), gaussian_spectrum.hpp,
// report.hpp (the tables).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "accuracy/bounds.hpp"
#include "accuracy/gaussian_spectrum.hpp"
#include "accuracy/report.hpp"
#include "accuracy/ride.hpp"
#include "accuracy/settings.hpp"
#include "common/estimate/calibration.hpp"
#include "common/estimate/estimator.hpp"
#include "common/summary/codec.hpp"
#include "common/summary/ride_summarizer.hpp"

using namespace paxsense;
using namespace paxsense::bench;

namespace {
double g_est_seconds = 0;
int g_est_calls = 0;
int g_wide_searches = 0;  // estimates whose deviance called for the table search's wide search
int g_braking_searches = 0;  // interim whole-ride spectra fitted as braking rides too (EstimatorOptions::interim_braking_model)
int g_braking_kept = 0;      // … of which the braking ride's fit was the likelier
int g_poor_fits = 0;      // estimates flagged poor_fit (Estimate::deviance_per_bin above the options' limits)
// PAXSENSE_ACCURACY_HINT: the final summaries estimated with a hint, and the kernel rows of the
// final summaries' table estimates (fine + coarse / 2, a coarse row holding half the bins).
int g_hinted = 0, g_load_hinted = 0, g_load_rechecks = 0;  // (a speed hint; a load hint alone; … rechecked by the fixed scans)
double g_final_rows = 0;

// Estimates a simulated ride with `used` (decoded and full precision) and its CRB under `truth`.
bool evaluate(const AccuracySettings& settings, const estimate::Estimator& used, const estimate::Estimator& reference,
              const estimate::Estimator& truth, const CarClass& real, Row& r, std::mt19937_64& rng, const estimate::Estimator* uncalibrated,
              double* uncal_err) {
  PsdSummary full;
  double vc = 0;
  r.track_seed = rng();
  r.sim_seed = rng();
  std::vector<PsdSummary> interims;
  if (!simulate(settings, real, r, &full, &vc, settings.hint ? &interims : nullptr)) return false;
  PsdSummary decoded = decode_summary(encode_summary(full));
  if (settings.gaussian) {
    std::mt19937_64 own(r.sim_seed ^ 0x6a09e667f3bcc909ULL);  // the ride's own draws: the same rides as without them
    decoded = gaussian_spectrum(truth, decoded, r.n, vc, own);
    full = decoded;
  }
  try {
    // (PAXSENSE_ACCURACY_HINT: the interim summaries' estimates in turn, as the server makes them;
    // the first with the previous ride's load, PAXSENSE_ACCURACY_PREVIOUS_LOAD.)
    std::optional<estimate::SearchHint> hint;
    std::optional<estimate::Prior> prior;  // (the ride's first summary's only)
    if (const auto load = previous_ride_load(settings, r.n, r.sim_seed)) {
      const auto from = estimate::from_previous_ride(*load, false, used.car());
      prior = from.prior, hint = from.hint;
    }
    for (const PsdSummary& p : interims) {
      try {
        const auto ie = used.estimate(decode_summary(encode_summary(p)), std::exchange(prior, std::nullopt), std::nullopt, hint);
        hint = estimate::search_hint(ie.speed_kmh, ie.passengers, ie.n_avg, ie.poor_fit);
      } catch (const estimate::EstimateError&) {
        hint.reset();  // (the server stores no estimate for it: the next is estimated without)
      }
    }
    const auto t0 = std::chrono::steady_clock::now();
    const auto e = used.estimate(decoded, prior, std::nullopt, hint);
    g_est_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++g_est_calls;
    g_wide_searches += static_cast<int>(e.work.wide_searches);
    g_poor_fits += e.poor_fit ? 1 : 0;
    g_braking_searches += static_cast<int>(e.work.braking_searches);
    g_braking_kept += e.work.braking_searches > 0 && e.ramps == 2 ? 1 : 0;
    r.est = e.passengers;
    r.lo = e.passengers_low;
    r.hi = e.passengers_high;
    g_hinted += static_cast<int>(e.work.hinted);
    g_load_hinted += static_cast<int>(e.work.load_hinted);
    g_load_rechecks += static_cast<int>(e.work.load_hint_rechecks);
    g_final_rows += e.work.fine_rows + 0.5 * e.work.coarse_rows;
    r.est_full = used.estimate(full, prior, std::nullopt, hint).passengers;
    r.est_exact = reference.estimate(decoded, prior).passengers;
    r.speed_est = e.speed_kmh;
    r.deviance_per_bin = e.deviance_per_bin;
    r.k = e.n_avg;
    r.cruise_only = decoded.cruise_only;
    const Bounds b = ride_bounds(truth, decoded, r.n, vc);
    r.crb_sd = b.crb, r.sb_sd = b.sandwich, r.cb_sd = b.correlated, r.cbm_sd = b.model, r.sbm_sd = b.whittle_model;
    if (uncalibrated) *uncal_err = std::fabs(uncalibrated->estimate(decoded).passengers - r.n);
  } catch (const estimate::EstimateError& ex) {
    std::printf("ride: no estimate (%s)\n", ex.what());
    return false;
  }
  return true;
}
}  // namespace

// `estimator_accuracy ride CLASS PASSENGERS KMH LENGTH TRACK_CLASS SENSOR_X TRACK_SEED SIM_SEED`: one
// ride simulated again from a large-error line of the model-known table, estimated by the table
// search and the exact search of the class, with −ℓ at each estimate. Seven more arguments (TRUE_DM
// TRUE_ES CAL_DM CAL_ES CAL_MASS_SD CAL_LOG_EI_SD CAL_CORR, from a calibrated car's line): the ride
// of that car, estimated with its calibration on the class's table, on a table of its own, and by
// the exact search. With PAXSENSE_ACCURACY_HINT (model known): the ride's interim summaries
// before it estimated in turn, and the table search with the hint they give, as the server.
int one_ride(const AccuracySettings& settings, char** a, bool calibrated) {
  const CarClass cls = builtin_car_class(a[0]);
  CarClass car = cls;
  estimate::Calibration cal;
  if (calibrated) {
    car.carbody_mass_kg += std::atof(a[8]);
    car.carbody_pitch_inertia_kgm2 *= car.carbody_mass_kg / cls.carbody_mass_kg;
    car.bending_stiffness_Nm2 *= std::atof(a[9]);
    cal.car_class = cls.name;
    cal.carbody_mass_offset_kg = std::atof(a[10]);
    cal.bending_stiffness_scale = std::atof(a[11]);
    cal.mass_offset_sd_kg = std::atof(a[12]);
    cal.log_stiffness_sd = std::atof(a[13]);
    cal.mass_stiffness_correlation = std::atof(a[14]);
  }
  Row r{};
  r.n = std::atoi(a[1]);
  r.kmh = std::atof(a[2]);
  r.length = std::atof(a[3]);
  r.track = std::atoi(a[4]);
  r.x = std::atof(a[5]);
  r.track_seed = std::strtoull(a[6], nullptr, 10);
  r.sim_seed = std::strtoull(a[7], nullptr, 10);
  PsdSummary full;
  double vc = 0;
  std::vector<PsdSummary> interims;
  if (!simulate(settings, car, r, &full, &vc, settings.hint && !calibrated ? &interims : nullptr)) return 1;
  const PsdSummary d = decode_summary(encode_summary(full));
  if (calibrated) {
    const CarClass used = estimate::apply_calibration(cls, cal);
    const estimate::Estimator shared(cls, cal, estimate::calibrated_options(cal, settings.options)),
        own(used, estimate::calibrated_options(cal, settings.options)), exact(used, estimate::calibrated_options(cal, settings.exact_options()));
    for (const auto* est : {&shared, &own, &exact}) {
      const auto e = est->estimate(d);
      std::printf("%s: %.1f [%.1f, %.1f] passengers at %.1f km/h, -l %.2f (K %u, %s spectrum)\n",
                  est == &shared ? "table search, class's table" : est == &own ? "table search, own table" : "exact search", e.passengers,
                  e.passengers_low, e.passengers_high, e.speed_kmh, e.neg_log_likelihood, e.n_avg, d.cruise_only ? "cruise" : "whole-ride");
    }
    return 0;
  }
  const estimate::Estimator table(car, settings.options), exact(car, settings.exact_options());
  std::optional<estimate::SearchHint> hint;
  std::optional<estimate::Prior> prior;
  if (const auto load = previous_ride_load(settings, r.n, r.sim_seed)) {
    const auto from = estimate::from_previous_ride(*load, false, table.car());
    prior = from.prior, hint = from.hint;
    std::printf("the previous ride's estimate (prior and load hint): %.1f passengers\n", *load);
  }
  for (const PsdSummary& p : interims) {
    const auto e = table.estimate(decode_summary(encode_summary(p)), std::exchange(prior, std::nullopt), std::nullopt, hint);
    std::printf("interim summary %.0f s in, table search%s: %.1f [%.1f, %.1f] passengers at %.1f km/h (K %u)\n",
                1e-3 * static_cast<double>(p.ride_end_ms - p.ride_start_ms), e.work.hinted ? " (speed hint)" : e.work.load_hinted ? " (load hint)" : "",
                e.passengers, e.passengers_low, e.passengers_high, e.speed_kmh, e.n_avg);
    hint = estimate::search_hint(e.speed_kmh, e.passengers, e.n_avg, e.poor_fit);
  }
  if (hint) {
    const auto e = table.estimate(d, prior, std::nullopt, hint);
    std::printf("table search with the hint: %.1f [%.1f, %.1f] passengers at %.1f km/h, -l %.2f, deviance %.2f a bin, %u fine + %u coarse rows\n",
                e.passengers, e.passengers_low, e.passengers_high, e.speed_kmh, e.neg_log_likelihood, e.deviance_per_bin, e.work.fine_rows,
                e.work.coarse_rows);
  }
  for (const auto* est : {&table, &exact}) {
    const auto e = est->estimate(d);
    std::printf("%s search: %.1f [%.1f, %.1f] passengers at %.1f km/h, -l %.2f (K %u, %s spectrum)\n", est == &table ? "table" : "exact", e.passengers,
                e.passengers_low, e.passengers_high, e.speed_kmh, e.neg_log_likelihood, e.n_avg, d.cruise_only ? "cruise" : "whole-ride");
  }
  return 0;
}

int main(int argc, char** argv) {
  const auto parsed = bench::settings_from_environment();
  if (!parsed) return 2;
  const bench::AccuracySettings& settings = *parsed;
  if ((argc == 10 || argc == 17) && std::string(argv[1]) == "ride") {
    try {
      return one_ride(settings, argv + 2, argc == 17);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "estimator_accuracy ride: %s\n", e.what());
      return 2;
    }
  }
  if (argc > 1 && std::string(argv[1]) == "ride") {
    std::fprintf(stderr, "usage: estimator_accuracy ride CLASS PASSENGERS KMH LENGTH TRACK_CLASS SENSOR_X TRACK_SEED SIM_SEED "
                         "[TRUE_DM TRUE_ES CAL_DM CAL_ES CAL_MASS_SD CAL_LOG_EI_SD CAL_CORR]\n");
    return 2;
  }
  if (settings.gaussian)
    std::printf("spectra: each cruise spectrum's band from a Gaussian process with the model's spectrum (PAXSENSE_ACCURACY_SPECTRA=gaussian)\n");
  std::printf("fleet's traction and braking %.2f m/s^2, the estimators assume %.2f; cruise spectra from %zu segments\n", settings.fleet_accel,
              settings.options.ramp_accel_mps2, settings.min_cruise_segments ? settings.min_cruise_segments : SummarizerOptions{}.min_cruise_segments);
  const int rides = argc > 1 ? std::atoi(argv[1]) : 960;
  const int cars = argc > 2 ? std::atoi(argv[2]) : 12;
  const int labels = argc > 3 ? std::atoi(argv[3]) : 10;
  const unsigned long long seed = argc > 4 ? std::strtoull(argv[4], nullptr, 10) : 20261213;
  if (rides < 1 || cars < 0 || labels < 2 || labels > 10) {
    std::fprintf(stderr, "usage: estimator_accuracy [RIDES=960] [CARS=12] [LABELLED_RIDES_PER_CAR=10, 2-10] [SEED=20261213]\n");
    return 2;
  }
  const CarClass steel = builtin_car_class("metro-zhou2009"), air = builtin_car_class("metro-zhou2009-air");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);

  // 1. Model known: every simulated car is exactly its class.
  {
    const estimate::Estimator est_steel(steel, settings.options), est_air(air, settings.options);
    const estimate::Estimator ref_steel(steel, settings.exact_options()), ref_air(air, settings.exact_options());
    const estimate::Estimator truth_steel(steel, settings.truth_options()), truth_air(air, settings.truth_options());
    std::vector<bench::Row> rows;
    for (int i = 0; i < rides; ++i) {
      bench::Row r = bench::random_row(rng, i, steel.bogie_half_distance_m);
      const auto& est = r.air ? est_air : est_steel;
      if (evaluate(settings, est, r.air ? ref_air : ref_steel, r.air ? truth_air : truth_steel, r.air ? air : steel, r, rng, nullptr, nullptr))
        rows.push_back(r);
    }
    bench::report("Model known (car = its class)", rows);
  }
  // 2. Real cars differ from their class (carbody mass +-1.5 t, EI +-5 %); each is calibrated on
  //    `labels` labelled rides (loads evenly 0-225, sensor at the centre; the issue allows at most
  //    10) and then tested on unseen rides. The labelled rides draw from their own generator, so
  //    that the test rides are the same whatever their number.
  if (cars > 0) {
    std::vector<bench::Row> rows;
    double uncal_sum = 0;
    int uncal_n = 0;
    const int per_car = std::max(1, rides / cars);
    for (int c = 0; c < cars; ++c) {
      const CarClass& cls = (c % 2) ? air : steel;
      CarClass real = cls;
      real.name = cls.name + "-car" + std::to_string(c);
      const double dm = -1500 + 3000 * U(rng), es = 0.95 + 0.1 * U(rng);
      real.carbody_mass_kg += dm;
      real.carbody_pitch_inertia_kgm2 *= real.carbody_mass_kg / cls.carbody_mass_kg;
      real.bending_stiffness_Nm2 *= es;
      std::vector<estimate::LabelledRide> labelled;
      std::mt19937_64 label_rng(rng());
      for (int k = 0; k < labels; ++k) {
        bench::Row r{};
        r.n = static_cast<int>(std::lround(225.0 * k / (labels - 1)));
        r.kmh = 40 + 40 * U(label_rng);
        r.length = 1800;
        r.track = 3 + static_cast<int>(4 * U(label_rng)) % 4;
        PsdSummary full;
        double vc;
        r.track_seed = label_rng();
        r.sim_seed = label_rng();
        if (simulate(settings, real, r, &full, &vc)) labelled.push_back({decode_summary(encode_summary(full)), static_cast<double>(r.n), {}});
      }
      estimate::Calibration cal;
      try {
        cal = estimate::calibrate(cls, labelled, settings.options);
      } catch (const estimate::CalibrationError& e) {
        std::printf("car %d: calibration failed: %s\n", c, e.what());
        continue;
      }
      std::printf("car %d (%s): true mass offset %+.0f kg, EI x%.3f; calibrated %+.0f +- %.0f kg, EI x%.3f +- %.3f (corr %+.2f) on %zu rides\n", c,
                  cls.name.c_str(), dm, es, cal.carbody_mass_offset_kg, cal.mass_offset_sd_kg, cal.bending_stiffness_scale,
                  cal.bending_stiffness_scale * cal.log_stiffness_sd, cal.mass_stiffness_correlation, labelled.size());
      const estimate::Estimator used(cls, cal, estimate::calibrated_options(cal, settings.options)),
          used_exact(estimate::apply_calibration(cls, cal), estimate::calibrated_options(cal, settings.exact_options())), truth(real, settings.truth_options()),
          raw(cls, settings.options);
      for (int i = 0; i < per_car; ++i) {
        bench::Row r = bench::random_row(rng, i, cls.bogie_half_distance_m);
        r.air = c % 2;
        r.calibrated = true, r.true_dm = dm, r.true_es = es, r.cal = cal;
        double ue = 0;
        if (evaluate(settings, used, used_exact, truth, real, r, rng, &raw, &ue)) {
          rows.push_back(r);
          uncal_sum += ue;
          ++uncal_n;
        }
      }
    }
    const std::string heading = "Calibrated cars (each car differs from its class; calibrated on " + std::to_string(labels) + " labelled rides)";
    bench::report(heading.c_str(), rows);
    std::printf("same rides without calibration (class model): MAE %.2f\n", uncal_sum / std::max(1, uncal_n));
  }
  std::printf("estimator time: %.2f ms per estimate (mean of %d incl. building each car's tables; bench/estimator_bench "
              "measures the speed)\n",
              1e3 * g_est_seconds / g_est_calls, g_est_calls);
  std::printf("wide searches (the table search's fit far worse than the model's scatter, EstimatorOptions::wide_search_deviance): %d of %d estimates\n",
              g_wide_searches, g_est_calls);
  std::printf("interim whole-ride spectra fitted as braking rides too (EstimatorOptions::interim_braking_model): %d of %d estimates, the braking "
              "fit kept in %d\n",
              g_braking_searches, g_est_calls, g_braking_kept);
  std::printf("final summaries' kernel rows (fine + coarse/2): %.1f a table estimate; with a hint (PAXSENSE_ACCURACY_HINT): %d of %d, "
              "with a load hint alone: %d (the fixed scans made too: %d)\n",
              g_final_rows / std::max(1, g_est_calls), g_hinted, g_est_calls, g_load_hinted, g_load_rechecks);
  std::printf("poor fits (Estimate::poor_fit, EstimatorOptions::poor_fit_deviance): %d of %d estimates\n", g_poor_fits, g_est_calls);
  return 0;
}
