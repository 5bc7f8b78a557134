#pragma once
// Passengers in a car from the PSD of its vertical acceleration over one ride.
//
// Method: a Whittle-likelihood fit of the half-car model to the measured Welch PSD P_k over the
// band (default 6–16 Hz, around the first bending mode, where nearly all the information is):
//   E_k(n, V, a) = a · m_k(n, V) + N0,   m_k = Σ_j K(f_k − f_j) |Σ_w H_w(f_j; n) e^{−iω_j τ_w(V)}|² S_shape(f_j; V)
//   −ℓ(n, V, a)  = K_avg · Σ_k [ ln E_k + P_k / E_k ]
// with H_w the per-wheelset responses (ModelBank), τ_w = (x_0 − x_w)/V the wheel delays, K the
// Hann kernel (so E_k is the expected Welch value, comb included), S_shape the FRA spectral
// shape at speed V (WelchModel), a the track level (a nuisance, profiled out by Newton's method)
// and N0 the sensor noise floor (known from the calibration: noise density in µg/√Hz). Speed V
// (20–110 km/h) is a second nuisance.
//
// Search (Search::kTable, the default): on a precomputed (speed, load) table (SpeedTable), speed
// scans at three loads with the noise-free closed-form profile find speed candidates; each is
// refined on the grid; then the exact likelihood (noise floor, Newton for a) is evaluated on
// the grid around the best point, profiled over speed by a parabola through three speed points,
// and the estimate and the interval come from parabolas through the profile's grid values.
// With a SearchHint (the speed an earlier summary of the same ride was fitted at) the first
// scans cover the speeds near it only: the same estimates in about 30 % fewer kernel rows
// (docs/accuracy.md, "Hints").
// Search::kExact does a similar search with model evaluations at continuous n and V (golden
// sections): about 130× slower; kept as the reference the table search is measured against
// (bench/estimator_accuracy, column dMAE_s; tests/common/estimate/table_search_test.cpp).
// The 95 % interval is the profile-likelihood interval in n with the χ² threshold inflated (see
// EstimatorOptions) for what the likelihood leaves out.
//
// Thread-safe (const). Cost per estimate: bench/estimator_bench (about 50 µs for a cruise
// spectrum with the table, docs/performance.md; a table is built once per car class, sensor
// position and Welch grid, about 1 s on two cores, and cached: get_speed_table; calibrated cars
// share their class's, below).
// Errors: EstimateError for a summary the model cannot explain (no averages, band outside the
// spectrum, another sample rate than the bank).

#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/estimate/model_bank.hpp"
#include "common/estimate/speed_table.hpp"
#include "common/estimate/occupancy.hpp"
#include "common/summary/summary.hpp"

namespace paxsense::estimate {

class EstimateError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct EstimatorOptions {
  double band_low_hz = 6.0;
  double band_high_hz = 16.0;
  double noise_ug_per_rthz = 150.0;   // sensor white-noise density (part of the model)
  double min_speed_kmh = 20.0;
  double max_speed_kmh = 110.0;
  // The 95 % interval is where the profile likelihood rises by χ²₁(0.95)/2 = 1.92 times F, the
  // variance inflation of the Whittle fit (whittle_inflation.hpp), computed per estimate from
  // the model's gradients at the fit and the Welch bins' correlation (Hann, 50 % overlap:
  // dsp/welch_correlation.hpp) — the likelihood treats the bins as independent, and a Hann
  // window's neighbouring bins are not (F ≈ 2 for this band and car) — times, for whole-ride
  // spectra, a factor for their unlike ramp and cruise segments (about 1.6 of it, the residuals'
  // dispersion) and the approximate speed-profile model: 2.25, what took the 95 % intervals of
  // 289 whole-ride spectra of estimator_accuracy 3840 0 10 4242 (rides none of the tables in
  // docs/accuracy.md use) to 94.8 % from 87.5 % with 1.5. Check coverage against counted rides
  // before relying on it.
  double interval_threshold = 1.920729;
  double interval_whole_ride_factor = 2.25;
  // Spectra of at most few_segments Welch averages (every ride's first interim summary, 20 s in:
  // two) take this factor on their threshold as well: with two segments the comb pins no speed
  // and the profile is far from its large-sample shape. 1.6 is what took the 95 % intervals of
  // the 960 such spectra of estimator_accuracy 960 0 10 4242 at 20 s (rides none of the tables
  // in docs/accuracy.md use) to 94.9 % from 85.8 % (docs/accuracy.md, "Interim summaries").
  double interval_few_segments_factor = 1.6;
  // The table search takes its shortcuts on the same spectra (coarse scans at every second coarse
  // speed, no load scan per candidate, a wider profile stride: table_search.hpp), with 35 %
  // fewer kernel rows there; 0 turns the factor and the shortcuts off.
  std::uint32_t few_segments = 2;
  bool interval_bin_correlation = true;  // false: F = 1 (the independent-bin interval)
  // A calibrated car's own uncertainty (Calibration's sds, calibration.hpp): the error of its
  // fitted mass and stiffness moves every estimate of the car alike, by δn = −δm/m_p +
  // δ(ln EI)·(M + n·m_p)/m_p (the bending mode holds EI/(M + n·m_p)); its variance is added to
  // the interval's (threshold × (1 + var_cal / (F · Whittle CRB))). Zeros: none (the class).
  struct ParameterUncertainty {
    double mass_sd_kg = 0;
    double log_stiffness_sd = 0;
    double correlation = 0;
  } calibration_uncertainty;
  // A spectrum of the whole ride (cruise_only false: the cruise was too short) is modelled as
  // the time average over traction and braking ramps of this acceleration; 0 disables that.
  double ramp_accel_mps2 = 1.0;
  // An interim summary's whole-ride spectrum (PsdSummary::final false, cruise_only false) is of
  // the ride so far: the traction ramp and the cruise (ride_ramps). A short ride may already be
  // braking when it is sent. With this set, such a spectrum is fitted both ways, as the ride so
  // far and as a ride with its braking ramp, and the likelier fit is kept (two searches for
  // those estimates; docs/accuracy.md, "Interim summaries").
  bool interim_braking_model = true;
  // The table search's check of its own result: when the best point's deviance (2(−ℓ − −ℓ of
  // the saturated model), about one per bin where the model holds) exceeds this many per bin of
  // the band, its scans missed the optimum and it scans nine loads more (table_search_models.cpp,
  // step 2d). 0 disables the check.
  double wide_search_deviance = 3.0;
  // An estimate is flagged poor_fit above these deviances per bin (Estimate::deviance_per_bin),
  // after any wide search: for cruise spectra 3.0 (simulated rides of the model at most 1.78 of
  // 1 776; a bogie sensor told it is at the centre 31–34, sensor noise four times the model's
  // 7–19, a tone at 13 Hz six times the spectrum 4.6–5.3), for whole-ride spectra, whose ramp
  // model is approximate, 5.0 (simulated at most 4.05 of 144; the same faults 3.2–11.9).
  double poor_fit_deviance = 3.0;
  double poor_fit_deviance_whole_ride = 5.0;
  enum class Search { kTable, kExact };
  Search search = Search::kTable;
  // Table search: the largest wheel-delay phase step between neighbouring table speeds (rad, at
  // the band's top frequency, widest wheel pair).
  double table_phase_step_rad = 0.25;
  // Table search with a SearchHint: its first coarse scans cover the coarse speeds within this
  // many coarse cells of the hinted speed (each cell a phase step of 4 rad at the band's top
  // frequency for the widest wheel pair: ±8 cells hold the comb's neighbouring minima either
  // side). The wide search (step 2d) still scans every speed. 0: hints are ignored.
  std::size_t hint_speed_cells = 8;
  // Table search with a SearchHint of a load and no speed (an earlier summary of the ride of
  // fewer than kHintMinAverages averages, or the car's previous ride): one first coarse scan, at
  // the hint's load, instead of three at fixed loads. false: such hints are ignored.
  bool hint_load_scan = true;
  // … and when the candidates of that scan end with the best fit further than this many
  // passengers from the hint's load, the three fixed scans are made too and their candidates
  // refined: the hint was off (the load changed wholesale at a stop) and its scan may have ranked
  // a wrong speed first (docs/accuracy.md, "The previous ride's load"). 0: never.
  double load_hint_recheck_passengers = 40;
  // The point estimate averaged over the speed modes the search found, each weighted by its
  // tempered likelihood (search_terms.hpp, average_over_modes); false: the best mode's load.
  bool average_speed_modes = true;
};

// What an earlier estimate of the same ride found (the ride so far, sent while the car moves:
// EstimationService passes the ride's latest estimate through search_hint): a ride's cruise speed
// does not change from one of its summaries to the next, so the table search need not scan every
// speed again (EstimatorOptions::hint_speed_cells); where the earlier spectrum held too few
// averages to pin the speed, its load places the first scan (EstimatorOptions::hint_load_scan).
// EstimationService gives a ride's first summary the load of the car's previous ride the same way
// (passengers change only at stops), without a speed.
struct SearchHint {
  double speed_kmh = 0;    // 0: no speed
  double passengers = -1;  // < 0: no load
};
// The hint an earlier estimate of the same ride gives: its speed, unless its spectrum held fewer
// than kHintMinAverages Welch averages (the first interim summary, 20 s in, holds two: the comb
// pins no speed), and its passengers, which the search uses only where it has no speed (a
// hint from such a spectrum): its first coarse scan at that load instead of three
// (EstimatorOptions::hint_load_scan). None from a poor fit (Estimate::poor_fit).
inline constexpr std::uint32_t kHintMinAverages = 6;
std::optional<SearchHint> search_hint(double speed_kmh, double passengers, std::uint32_t n_avg, bool poor_fit);

// Prior from the previous ride: passengers change only at stops, so it is broad.
struct Prior {
  double mean = 0;
  double sd = 1e9;
};

// What the car's previous ride's final estimate of `passengers` gives a ride's first summary
// (EstimationService, and the benchmarks as it): a prior at that load with an sd of half the
// car's rated capacity, and, unless that estimate was a poor fit, its load as a search hint
// without a speed (another ride's).
struct FromPreviousRide {
  Prior prior;
  std::optional<SearchHint> hint;
};
FromPreviousRide from_previous_ride(double passengers, bool poor_fit, const CarClass& car);

// What a track segment's history says about its track level a (learned by calibrate() from
// labelled rides tagged with the segment): a Gaussian prior on ln a. Sharper than profiling a
// freely, it narrows the interval on that segment.
struct TrackPrior {
  double log_level_mean = 0;
  double log_level_sd = 1;
  int rides = 0;  // rides it was learned from
};

// What the table search did for one estimate: the model rows its likelihood kernels evaluated on
// the fine grid and on the coarse one (bin pairs, half the bins). A count of work that does not
// depend on the machine's speed, for benchmarks; zero for the exact search.
struct SearchWork {
  std::uint32_t fine_rows = 0, coarse_rows = 0;
  std::uint32_t wide_searches = 0;  // 1 when the fit's deviance called for the wide search (EstimatorOptions)
  // 1 when an interim whole-ride spectrum was fitted as a braking ride too
  // (EstimatorOptions::interim_braking_model); the rows above count both fits.
  std::uint32_t braking_searches = 0;
  std::uint32_t hinted = 0;  // 1 when the first scans covered the hint's speeds only (SearchHint)
  std::uint32_t load_hinted = 0;  // 1 when the first coarse scan was one, at the hint's load (SearchHint)
  std::uint32_t load_hint_rechecks = 0;  // 1 when the fixed scans were made after it too (load_hint_recheck_passengers)
};

struct Estimate {
  double passengers = 0;
  double passengers_low = 0;
  double passengers_high = 0;
  double load_percent = 0;
  OccupancyStatus status = OccupancyStatus::kNoDataAvailable;
  double speed_kmh = 0;        // fitted nuisance
  double track_level = 0;      // fitted nuisance a (relative A_v of the FRA shape)
  double neg_log_likelihood = 0;
  // How well the model explains the spectrum: the fit's deviance over the band, 2(−ℓ − −ℓ of
  // the saturated model E = P) without the priors, per bin. About 1 where the model holds
  // (simulated cruise spectra 0.8–1.8, whole-ride spectra, whose ramp model is approximate, up
  // to about 4: docs/accuracy.md); far above, the sensor is not where or what the summary and
  // the options say (position, noise), or it sees vibration the model does not hold, and the
  // estimate means little. (A car heavier or softer than its class does not show: its mass looks
  // like passengers, which is what calibration is for.)
  double deviance_per_bin = 0;
  bool poor_fit = false;  // deviance_per_bin above EstimatorOptions::poor_fit_deviance
  double variance_inflation = 1;  // F of the interval (EstimatorOptions::interval_threshold)
  double calibration_sd = 0;       // sd in passengers from the calibration's uncertainty, at this estimate
  std::uint32_t n_avg = 0;
  // The speed profile of the kept fit: 0 a cruise spectrum, 2 a whole ride (traction, cruise,
  // braking), 1 the ride so far (traction and cruise; an interim summary).
  int ramps = 0;
  bool at_bound = false;       // the optimum lies on the 0 or max passenger bound
  SearchWork work;
};

struct Calibration;  // calibration.hpp

// Where a calibrated car's loads lie among its class's (calibration.hpp: a mass offset Δm and a
// bending-stiffness scale s): the car at n passengers is modelled as the class car at
// n' = scale·n + offset. The bending mode holds EI/(M + n·m_p), so the car's s·EI/(M + Δm + n·m_p)
// is the class's at n' = n/s + (M(1/s − 1) + Δm/s)/m_p; the rigid-body and bogie modes, which the
// mapping moves a little, matter little in the band. The class car then has 1/s of the car's
// mass, so its model PSD is s² times the car's: the track level fitted on the class's table is
// the car's times scale² (= 1/s²). Measured against the calibrated car's own model (profiles of
// −ℓ on simulated rides, Δm ±1.5 t, s 0.95–1.05, both classes and mounts): the minimum in n
// moved by 0.16 passengers rms, 0.08 of the estimate's sd, and ln a by −2 ln s to within 0.01
// (docs/accuracy.md).
struct ClassLoadMap {
  double scale = 1, offset = 0;
};
// The map of a calibration for cls, when the car's 0 … kMaxPassengers lie within the class
// table's loads (kTableLoads); otherwise none, and the car needs a table of its own.
std::optional<ClassLoadMap> class_table_map(const CarClass& cls, const Calibration& cal);

namespace detail {
class TableSearch;  // table_search.hpp
}

class Estimator {
 public:
  Estimator(const CarClass& car, const EstimatorOptions& opt = {});
  // A calibrated car: cls with cal applied (apply_calibration), opt as calibrated_options(cal, …)
  // makes them. Its table search runs on the class's table through the ClassLoadMap, so that all
  // calibrated cars of a class share one table per sensor position instead of a table each
  // (69 MB and about 3 s of build each, the ramp part included), when the car's
  // 0 … kMaxPassengers map inside the table's loads (kTableLoads: about ±1.5 t of mass and ±5 %
  // of stiffness); otherwise on a table of its own. The exact search uses the calibrated car's
  // own model. Throws CalibrationError as apply_calibration does.
  Estimator(const CarClass& cls, const Calibration& cal, const EstimatorOptions& opt);
  // Estimates from the summaries of one ride (interim ones included: the one with the most
  // averages, the latest, is used). Throws EstimateError.
  // With track, the ride is on a segment whose track level is known from its history.
  // With hint, the speed an earlier summary of the same ride was fitted at (table search only).
  Estimate estimate(const std::vector<PsdSummary>& ride, const std::optional<Prior>& prior = std::nullopt,
                    const std::optional<TrackPrior>& track = std::nullopt, const std::optional<SearchHint>& hint = std::nullopt) const;
  Estimate estimate(const PsdSummary& s, const std::optional<Prior>& prior = std::nullopt,
                    const std::optional<TrackPrior>& track = std::nullopt, const std::optional<SearchHint>& hint = std::nullopt) const {
    return estimate(std::vector<PsdSummary>{s}, prior, track, hint);
  }
  // −ℓ at given (n, V) with the level profiled out, as the search evaluates it (a whole ride's
  // spectrum over the ramps of ramp_accel_mps2; for tests, benchmarks, the CRB, the fit endpoint).
  double neg_log_likelihood(const PsdSummary& s, double n, double speed_mps, double* level = nullptr) const;
  // Expected Welch PSD of the model at (n, V, a) for the summary's band bins (for plots).
  std::vector<double> model_psd(const PsdSummary& s, double n, double speed_mps, double level) const;
  const EstimatorOptions& options() const { return opt_; }
  const CarClass& car() const { return car_; }
  // Whether the table search runs on the class's table (the calibrated constructor, in range),
  // and through which map.
  bool on_class_table() const { return table_class_.has_value(); }
  const ClassLoadMap& class_load_map() const { return map_; }

 private:
  friend class detail::TableSearch;  // the table search's interval reads interval_threshold
  std::shared_ptr<const ModelBank> bank_for(const PsdSummary& s) const;
  BankKey key_for(const PsdSummary& s) const;
  std::shared_ptr<const SpeedTable> table_for(const PsdSummary& s) const;
  // Δ(−ℓ) of the interval for F = inflation, the Whittle information (per passenger², profiled)
  // and the estimate n; into *cal_sd the calibration's sd at n.
  double interval_threshold(const PsdSummary& s, double inflation, double information, double n, double* cal_sd) const;
  Estimate estimate_exact(const PsdSummary& s, const std::optional<Prior>& prior, const std::optional<TrackPrior>& track) const;
  Estimate estimate_table(const PsdSummary& s, const std::optional<Prior>& prior, const std::optional<TrackPrior>& track,
                          const std::optional<SearchHint>& hint) const;
  // A search's estimate of s completed: n_avg, poor_fit, load and occupancy status.
  Estimate finish(const PsdSummary& s, Estimate e) const;
  CarClass car_;
  EstimatorOptions opt_;
  std::string car_json_;  // the class as BankKey wants it, serialised once
  // The calibrated constructor's class and its JSON, when the car is searched on the class's
  // table, and the map (the identity otherwise).
  std::optional<CarClass> table_class_;
  std::string table_class_json_;
  ClassLoadMap map_;
  // The tables this estimator used, by summary geometry (a car has one or two sensor
  // positions); not owned: get_speed_table's cache decides how long they live.
  mutable std::mutex tables_mu_;
  mutable std::vector<std::pair<BankKey, std::weak_ptr<const SpeedTable>>> tables_;
};

// A fleet's service acceleration as an operator gives it (paxsense-server and the CLI's
// --service-accel, for EstimatorOptions::ramp_accel_mps2): none when it lies in 0.3-2.0 m/s²,
// else what is wrong with it ("must be 0.3-2.0 m/s^2"), for the caller to prefix with its name.
std::optional<std::string> service_accel_problem(double mps2);

// The bank key for a summary (sensor position, Welch grid) under these options.
BankKey bank_key(const CarClass& car, const PsdSummary& s, const EstimatorOptions& opt);
// −ℓ of one summary at (n, V) against a given bank, level profiled out: the estimator's own model,
// so a spectrum of a whole ride (cruise_only false) is taken over ramps at ramp_accel_mps2 up to
// the cruise speed V (WelchModel::over_ride; 0: as a cruise at V). Throws EstimateError.
double whittle_neg_log_likelihood(const ModelBank& bank, const PsdSummary& s, double n, double speed_mps, double noise_ug_per_rthz,
                                  double ramp_accel_mps2, double* level = nullptr);

}  // namespace paxsense::estimate
