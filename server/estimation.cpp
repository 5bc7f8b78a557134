#include "server/estimation.hpp"

#include <chrono>
#include <cmath>
#include <map>

#include <nlohmann/json.hpp>

#include "common/estimate/calibration.hpp"
#include "common/estimate/speed_table.hpp"
#include "common/util/log_line.hpp"
#include "common/util/time.hpp"

namespace paxsense::server {

std::shared_ptr<const estimate::Estimator> EstimationService::estimator_for(const CarRow& car) {
  const std::string key = car.car_class + "|" + car.calibration.value_or("");
  std::lock_guard l(mu_);
  auto it = estimators_.find(key);
  if (it != estimators_.end()) return it->second;
  const CarClass cls = builtin_car_class(car.car_class);
  std::shared_ptr<const estimate::Estimator> e;
  if (car.calibration) {
    // On the class's table through the calibration's load map (estimator.hpp): calibrated cars
    // share their class's tables.
    const auto cal = estimate::calibration_from_json(nlohmann::json::parse(*car.calibration));
    e = std::make_shared<const estimate::Estimator>(cls, cal, estimate::calibrated_options(cal, options_));
    if (!e->on_class_table())
      LogLine() << "paxsense-server: car " << car.car_id << "'s calibration (" << cal.carbody_mass_offset_kg << " kg, stiffness x"
                << cal.bending_stiffness_scale << ") lies beyond its class's table; it gets an estimator table of its own (about 69 MB)";
  } else {
    e = std::make_shared<const estimate::Estimator>(cls, options_);
  }
  // One per car class and calibration: a calibrated fleet has one per car, each about 3 kB and
  // 40 µs to make (measured), so that a fleet of up to kMaxEstimators calibrated cars keeps all of
  // them (about 60 MB); beyond it the map starts over. (It started over past 1 000 before, which
  // made every upload of a larger calibrated fleet build its car's estimator again.)
  constexpr std::size_t kMaxEstimators = 20000;
  if (estimators_.size() >= kMaxEstimators) estimators_.clear();
  estimators_.emplace(key, e);
  return e;
}

std::vector<EstimateRow> EstimationService::estimate_batch(const std::vector<PsdSummary>& batch, const CarRow& car,
                                                          const std::set<std::uint64_t>& skip, std::optional<EstimateRow> previous) {
  return pool_.run([&] { return estimate_batch_here(batch, car, skip, std::move(previous)); });
}

std::vector<EstimateRow> EstimationService::estimate_batch_here(const std::vector<PsdSummary>& batch, const CarRow& car,
                                                               const std::set<std::uint64_t>& skip,
                                                               std::optional<EstimateRow> previous) {
  std::vector<EstimateRow> out;
  // The car's estimator once for the batch (a key built and a map searched under the lock per
  // summary before). When it cannot be had, each summary's estimate says why.
  std::shared_ptr<const estimate::Estimator> est;
  try {
    est = estimator_for(car);
  } catch (const std::exception&) {
  }
  // Each ride's latest seq in the batch (RideKey: a ride cut short by an agent's restart is
  // another ride than the next one, which takes its number): its interim summaries before that
  // are superseded.
  std::map<RideKey, std::uint64_t> latest;
  for (const PsdSummary& s : batch) {
    auto [it, added] = latest.emplace(ride_of(s), s.seq);
    if (!added) it->second = std::max(it->second, s.seq);
  }
  std::int64_t superseded = 0;
  for (const PsdSummary& s : batch) {
    if (skip.count(s.seq)) continue;
    if (!s.final && latest[ride_of(s)] > s.seq) {
      ++superseded;
      continue;
    }
    if (auto r = estimate_one(est.get(), s, car, previous)) {
      previous = r;
      out.push_back(std::move(*r));
    }
  }
  if (superseded > 0) metrics_.add_superseded(superseded);
  return out;
}

std::optional<EstimateRow> EstimationService::estimate_one(const estimate::Estimator* known, const PsdSummary& s, const CarRow& car,
                                                          const std::optional<EstimateRow>& prev) {
  // The estimator's CPU time (paxsense_estimator_seconds_total): not the wall time, which counts
  // the waits for a core behind the I/O threads too.
  const double t0 = thread_cpu_s();
  try {
    std::shared_ptr<const estimate::Estimator> found;
    if (!known) found = estimator_for(car);
    const estimate::Estimator* est = known ? known : found.get();
    std::optional<estimate::Prior> prior;
    std::optional<estimate::SearchHint> hint;
    const bool same_ride = prev && prev->ride() == ride_of(s);
    if (prev && prev->final && !same_ride && s.ride_start_ms - prev->ride_end_ms < 30 * 60 * 1000) {
      const estimate::FromPreviousRide from = estimate::from_previous_ride(prev->passengers, prev->poor_fit, est->car());
      prior = from.prior;
      // The previous ride's load places the first scan of this ride's first summary. Nearer the
      // ride's load than the fixed scans' on most rides, since passengers change only at stops;
      // docs/accuracy.md measures it against loads that changed wholesale (a terminus).
      if (previous_ride_hints_) hint = from.hint;
    }
    // An earlier estimate of this ride (its interim summary) gives the search its speed, or from
    // a spectrum of too few averages to pin one its load alone (estimate::search_hint).
    if (same_ride)
      hint = estimate::search_hint(prev->speed_kmh, prev->passengers, prev->n_avg, prev->poor_fit);
    const estimate::Estimate e = est->estimate(s, prior, std::nullopt, hint);
    EstimateRow r;
    r.car_id = s.car_id;
    r.device_id = s.device_id;
    r.seq = s.seq;
    r.ride_seq = s.ride_seq;
    r.final = s.final;
    r.ride_start_ms = s.ride_start_ms;
    r.ride_end_ms = s.ride_end_ms;
    r.computed_ms = utc_now_ms();
    r.passengers = e.passengers;
    r.passengers_low = e.passengers_low;
    r.passengers_high = e.passengers_high;
    r.load_percent = e.load_percent;
    r.occupancy_status = estimate::to_string(e.status);
    r.speed_kmh = e.speed_kmh;
    r.n_avg = e.n_avg;
    r.deviance_per_bin = e.deviance_per_bin;
    r.poor_fit = e.poor_fit;
    metrics_.record_estimate(thread_cpu_s() - t0, true, e.poor_fit, e.work.hinted > 0, e.work.load_hinted > 0);
    if (e.poor_fit) note_poor_fit(s, e);
    return r;
  } catch (const std::exception& ex) {
    metrics_.record_estimate(thread_cpu_s() - t0, false);
    LogLine() << "paxsense-server: no estimate for car " << s.car_id << " seq " << s.seq << ": " << ex.what();
    return std::nullopt;
  }
}

void EstimationService::note_poor_fit(const PsdSummary& s, const estimate::Estimate& e) {
  std::uint64_t count = 0;
  {
    std::lock_guard l(poor_fit_mu_);
    PoorFits& p = poor_fits_[s.car_id];
    ++p.since;
    const std::int64_t now = utc_now_ms();
    if (p.logged_ms != 0 && now - p.logged_ms < kPoorFitLogInterval) return;
    p.logged_ms = now;
    count = p.since;
    p.since = 0;
  }
  LogLine() << "paxsense-server: car " << s.car_id << " seq " << s.seq << ": its spectrum fits the model poorly (deviance "
            << std::round(e.deviance_per_bin * 10) / 10 << " per bin, about 1 where the model holds; " << count
            << (count == 1 ? " such estimate" : " such estimates") << " of this car since the last line like this): check its sensor's "
            << "position and noise and the car's class or calibration; these estimates are flagged poor_fit in the API";
}

std::size_t EstimationService::warm_up(const std::function<bool()>& stop) {
  std::set<std::string> seen;
  std::size_t n = 0;
  const std::uint64_t evictions = estimate::speed_table_cache_stats().evictions;
  for (const CarRow& car : store_.cars()) {
    if (stop()) break;
    if (estimate::speed_table_cache_stats().evictions > evictions) {
      // A table warmed was dropped for the budget: the fleet's tables do not all fit, and warming
      // on would only drop the ones just built.
      LogLine() << "paxsense-server: estimator table warm-up stopped after " << n
                << " cars: the fleet needs more tables than --estimator-cache-mb holds (uploads will build and drop them in turn)";
      break;
    }
    if (car.retired_ms) continue;
    const auto latest = store_.latest_summary(car.car_id);
    if (!latest) continue;
    const PsdSummary& s = latest->summary;
    const std::string key = car.car_class + "|" + car.calibration.value_or("") + "|" + std::to_string(s.position_m) + "|" +
                            std::to_string(s.fs_hz) + "|" + std::to_string(s.nperseg);
    if (!seen.insert(key).second) continue;
    PsdSummary turned = s;
    turned.cruise_only = !s.cruise_only;
    for (const PsdSummary* x : {&s, static_cast<const PsdSummary*>(&turned)}) {
      try {
        estimator_for(car)->estimate(*x);
      } catch (const std::exception&) {
        // A summary the model cannot use warms nothing; its uploads will say why.
      }
    }
    ++n;
  }
  return n;
}

}  // namespace paxsense::server
