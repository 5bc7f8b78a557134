#pragma once
// Estimation on ingest: runs the common estimator on every uploaded summary with the car's class
// (and calibration); the estimates are committed with the summaries. The previous ride's final estimate, when recent, is a broad
// prior (σ = half the rated capacity): passengers change at stops, so it only breaks ties.
// Estimators (and their model banks) are built once per car class and shared. Thread-safe.
// A summary the model cannot use (e.g. too short for the band) gets no estimate; that is logged
// and counted, and the summary stays stored.

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>

#include "common/estimate/estimator.hpp"
#include "server/metrics.hpp"
#include "server/store/store.hpp"
#include "server/work_pool.hpp"

namespace paxsense::server {

class EstimationService {
 public:
  // options: the estimator's for every car (a calibrated car's with its calibration's noise and
  // uncertainty on top: calibrated_options). threads: how many uploads' estimates run at once
  // (0: one per core; a WorkPool of 0 has 1).
  EstimationService(Store& store, Metrics& metrics, const estimate::EstimatorOptions& options = {}, unsigned threads = 0)
      : store_(store), metrics_(metrics), options_(options), pool_(threads > 0 ? threads : std::thread::hardware_concurrency()) {}
  const estimate::EstimatorOptions& options() const { return options_; }
  // Whether a ride's first summary is searched from the load of the car's previous ride's final
  // estimate, where that estimate is its prior (on by default; paxsense-server
  // --no-previous-ride-hint). Set before the first estimate.
  void set_previous_ride_hints(bool on) { previous_ride_hints_ = on; }
  // The summaries of one upload (of one car, in order), estimated in turn: each ride's prior
  // from the estimate before it, the first's from `previous`, the car's latest stored estimate
  // (Store::latest_estimate, which the upload route reads with its other lookups in one
  // Store::ReadScope). On the service's pool of threads (WorkPool: at most one upload's
  // estimates per thread at once, however many callers wait; an estimator table's build, 1–4 s
  // the first time a class and sensor position is needed, holds one of them meanwhile, which is
  // why warm_up builds them at start). Stores nothing: the caller commits them with the
  // summaries (Store::insert_summaries). Returns those that got one. Summaries whose seq is in
  // `skip` (the device's duplicates) are left out, and so is an interim summary superseded in
  // its batch (a later summary of the same ride in it, as in an agent's backlog after a spell
  // offline): signage, feeds and the car's latest show a ride's latest estimate, and the later
  // summary holds the ride so far and more. Those are counted (paxsense_estimates_superseded_total)
  // and stay stored, without an estimate of their own.
  std::vector<EstimateRow> estimate_batch(const std::vector<PsdSummary>& batch, const CarRow& car, const std::set<std::uint64_t>& skip,
                                          std::optional<EstimateRow> previous);
  // The estimator for a car (class, plus calibration when it has one). Throws on a bad class.
  std::shared_ptr<const estimate::Estimator> estimator_for(const CarRow& car);
  // Builds the estimator tables the fleet's next uploads will need before they arrive, so that
  // after a restart the first upload of each car class and sensor position does not wait 1–4 s
  // for its table (and every upload needing the same table behind it). Estimates the latest
  // stored summary of each active car whose (class, calibration, sensor position, Welch grid)
  // no earlier car had, once as stored and once with its cruise-only flag turned (a whole ride
  // needs the table's ramp part as well); the results are dropped. Uploads that need a table
  // meanwhile wait for the same build, never a second one. Checks `stop` between cars, and
  // stops (with a log line) once the table cache has dropped a table for its budget: a fleet
  // whose tables do not fit gains nothing from warming. Returns the number of cars estimated.
  std::size_t warm_up(const std::function<bool()>& stop);
  Store& store_;
  Metrics& metrics_;
  std::mutex mu_;
  std::map<std::string, std::shared_ptr<const estimate::Estimator>> estimators_;  // by class + calibration
  const estimate::EstimatorOptions options_;

 private:
  std::vector<EstimateRow> estimate_batch_here(const std::vector<PsdSummary>& batch, const CarRow& car, const std::set<std::uint64_t>& skip,
                                              std::optional<EstimateRow> previous);
  // One summary's estimate, without storing it, by the car's estimator `est` (when null: found
  // for the car, and a failure to find it is this summary's failure); `previous` is the car's
  // latest estimate so far (the prior). Records the estimate's time and failure in the metrics.
  std::optional<EstimateRow> estimate_one(const estimate::Estimator* est, const PsdSummary& s, const CarRow& car,
                                          const std::optional<EstimateRow>& previous);
  // An estimate flagged poor_fit: logged with the car, at most once per car in
  // kPoorFitLogInterval (a car whose sensor is off uploads a ride every minute or two), the
  // line counting the car's poor fits since its last one.
  void note_poor_fit(const PsdSummary& s, const estimate::Estimate& e);
  static constexpr std::int64_t kPoorFitLogInterval = 3600 * 1000;  // ms
  struct PoorFits {
    std::int64_t logged_ms = 0;
    std::uint64_t since = 0;
  };
  std::mutex poor_fit_mu_;
  std::map<std::string, PoorFits> poor_fits_;  // by car
  bool previous_ride_hints_ = true;
  WorkPool pool_;  // last: its threads stop before the rest goes
};

}  // namespace paxsense::server
