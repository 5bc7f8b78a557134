#include "server/estimation.hpp"

#include <chrono>
#include <iostream>

#include "common/util/time.hpp"

namespace paxsense::server {

std::shared_ptr<const estimate::Estimator> EstimationService::estimator_for(const std::string& car_class) {
  std::lock_guard l(mu_);
  auto it = estimators_.find(car_class);
  if (it != estimators_.end()) return it->second;
  auto e = std::make_shared<const estimate::Estimator>(builtin_car_class(car_class));
  estimators_.emplace(car_class, e);
  return e;
}

std::optional<EstimateRow> EstimationService::on_summary(const PsdSummary& s, const std::string& car_class) {
  const auto t0 = std::chrono::steady_clock::now();
  try {
    auto est = estimator_for(car_class);
    std::optional<estimate::Prior> prior;
    if (auto prev = store_.latest_estimate(s.car_id); prev && prev->final && prev->ride_seq != s.ride_seq &&
                                                       s.ride_start_ms - prev->ride_end_ms < 30 * 60 * 1000)
      prior = estimate::Prior{prev->passengers, 0.5 * est->car().rated_capacity()};
    const estimate::Estimate e = est->estimate(s, prior);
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
    store_.insert_estimate(r);
    metrics_.record_estimate(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), true);
    return r;
  } catch (const std::exception& ex) {
    metrics_.record_estimate(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), false);
    std::cerr << "paxsense-server: no estimate for car " << s.car_id << " seq " << s.seq << ": " << ex.what() << "\n";
    return std::nullopt;
  }
}

}  // namespace paxsense::server
