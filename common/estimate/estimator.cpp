#include "common/estimate/estimator.hpp"

// The estimator's set-up and dispatch: its classes and tables, the interval's threshold; the two
// searches are in estimator_exact.cpp and table_search.hpp (its steps in table_search*.cpp).
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <vector>

#include "common/estimate/calibration.hpp"
#include "common/estimate/speed_table.hpp"

namespace paxsense::estimate {
namespace {

const PsdSummary& pick(const std::vector<PsdSummary>& ride) {
  if (ride.empty()) throw EstimateError("no summary to estimate from");
  const PsdSummary* best = &ride[0];
  for (const auto& s : ride)
    if (s.n_avg > best->n_avg || (s.n_avg == best->n_avg && s.final && !best->final)) best = &s;
  return *best;
}

}  // namespace

Estimator::Estimator(const CarClass& car, const EstimatorOptions& opt) : car_(car), opt_(opt) {
  if (car.model != VehicleModel::kHalfCar) throw EstimateError("car class '" + car.name + "' is not a half_car class");
  car_json_ = car_class_to_json(car_).dump();
}

std::optional<ClassLoadMap> class_table_map(const CarClass& cls, const Calibration& cal) {
  const double s = cal.bending_stiffness_scale, mp = cls.passenger_mass_kg;
  const ClassLoadMap map{1.0 / s, (cls.carbody_mass_kg * (1.0 / s - 1.0) + cal.carbody_mass_offset_kg / s) / mp};
  // In range with a grid step to spare at either end (the search's end points are the grid
  // points just outside 0 … kMaxPassengers).
  const double lo = kTableLoads.lo + kTableLoads.step, hi = kTableLoads.lo + kTableLoads.step * static_cast<double>(kTableLoads.count - 2);
  if (!(map.offset >= lo && map.scale * kMaxPassengers + map.offset <= hi)) return std::nullopt;
  return map;
}

Estimator::Estimator(const CarClass& cls, const Calibration& cal, const EstimatorOptions& opt) : Estimator(apply_calibration(cls, cal), opt) {
  if (const auto map = class_table_map(cls, cal)) {
    map_ = *map;
    table_class_ = cls;
    table_class_json_ = car_class_to_json(cls).dump();
  }
}

namespace {
BankKey make_key(std::string car_class_json, const PsdSummary& s, const EstimatorOptions& opt) {
  BankKey key;
  key.car_class_json = std::move(car_class_json);
  key.position_m = s.position_m;
  key.fs_hz = s.fs_hz;
  key.nperseg = s.nperseg;
  key.band_low_hz = opt.band_low_hz;
  key.band_high_hz = opt.band_high_hz;
  return key;
}
}  // namespace

BankKey Estimator::key_for(const PsdSummary& s) const {
  if (s.n_avg == 0) throw EstimateError("summary has no Welch averages");
  if (std::fabs(s.position_m) > car_.carbody_length_m / 2) throw EstimateError("sensor position is off the carbody");
  return make_key(car_json_, s, opt_);
}

namespace {
void check_covers(const ModelBank& bank, const PsdSummary& s) {
  if (bank.bin_lo() < s.first_bin || bank.bin_hi() >= s.first_bin + s.psd.size())
    throw EstimateError("summary spectrum does not cover the estimator band");
}
}  // namespace

std::shared_ptr<const ModelBank> Estimator::bank_for(const PsdSummary& s) const {
  auto bank = get_model_bank(car_, key_for(s));
  check_covers(*bank, s);
  return bank;
}

std::shared_ptr<const SpeedTable> Estimator::table_for(const PsdSummary& s) const {
  if (s.n_avg == 0) throw EstimateError("summary has no Welch averages");
  auto same = [&](const BankKey& k) { return k.position_m == s.position_m && k.fs_hz == s.fs_hz && k.nperseg == s.nperseg; };
  {
    std::lock_guard l(tables_mu_);
    for (const auto& [k, w] : tables_)
      if (same(k))
        if (auto t = w.lock()) {
          check_covers(t->bank(), s);
          return t;
        }
  }
  BankKey key = key_for(s);
  if (table_class_) key.car_class_json = table_class_json_;
  auto table = get_speed_table(table_class_ ? *table_class_ : car_, key, opt_.min_speed_kmh / 3.6, opt_.max_speed_kmh / 3.6,
                               opt_.table_phase_step_rad);
  check_covers(table->bank(), s);
  std::lock_guard l(tables_mu_);
  std::erase_if(tables_, [&](const auto& e) { return same(e.first) || e.second.expired(); });
  tables_.emplace_back(key, table);
  return table;
}

std::optional<std::string> service_accel_problem(double mps2) {
  if (mps2 >= 0.3 && mps2 <= 2.0) return std::nullopt;
  return "must be 0.3-2.0 m/s^2";
}

std::optional<SearchHint> search_hint(double speed_kmh, double passengers, std::uint32_t n_avg, bool poor_fit) {
  if (poor_fit) return std::nullopt;
  SearchHint h;
  if (n_avg >= kHintMinAverages && speed_kmh > 0) h.speed_kmh = speed_kmh;
  if (passengers >= 0) h.passengers = passengers;
  if (!(h.speed_kmh > 0) && !(h.passengers >= 0)) return std::nullopt;
  return h;
}

FromPreviousRide from_previous_ride(double passengers, bool poor_fit, const CarClass& car) {
  return {Prior{passengers, 0.5 * car.rated_capacity()}, search_hint(0, passengers, 0, poor_fit)};
}

BankKey bank_key(const CarClass& car, const PsdSummary& s, const EstimatorOptions& opt) {
  return make_key(car_class_to_json(car).dump(), s, opt);
}

Estimate Estimator::estimate(const std::vector<PsdSummary>& ride, const std::optional<Prior>& prior,
                             const std::optional<TrackPrior>& track, const std::optional<SearchHint>& hint) const {
  const PsdSummary& s = pick(ride);
  if (opt_.search == EstimatorOptions::Search::kTable) return finish(s, estimate_table(s, prior, track, hint));  // (fits both models itself: step 2c)
  Estimate e = estimate_exact(s, prior, track);
  // The exact search: the ride so far, or a short ride already braking, by two whole searches;
  // the likelier fit is kept (both have the same parameters, bins and priors, so their −ℓ
  // compare directly).
  if (opt_.interim_braking_model && e.ramps == 1) {
    PsdSummary braking = s;
    braking.final = true;  // (ride_ramps: both ramps)
    Estimate b = estimate_exact(braking, prior, track);
    if (b.neg_log_likelihood < e.neg_log_likelihood) e = std::move(b);
    e.work.braking_searches = 1;
  }
  return finish(s, std::move(e));
}

Estimate Estimator::finish(const PsdSummary& s, Estimate e) const {
  e.n_avg = s.n_avg;
  e.poor_fit = e.deviance_per_bin > (s.cruise_only ? opt_.poor_fit_deviance : opt_.poor_fit_deviance_whole_ride);
  e.load_percent = load_percent(e.passengers, car_.seated_capacity, car_.standing_capacity);
  e.status = occupancy_status(e.passengers, car_.seated_capacity, car_.standing_capacity);
  return e;
}

double Estimator::interval_threshold(const PsdSummary& s, double inflation, double information, double n, double* cal_sd) const {
  const double f = (opt_.interval_bin_correlation ? inflation : 1.0) * (s.cruise_only ? 1.0 : opt_.interval_whole_ride_factor) *
                   (s.n_avg <= opt_.few_segments ? opt_.interval_few_segments_factor : 1.0);
  // The calibration's variance at n, against the fit's own (F / information).
  const auto& u = opt_.calibration_uncertainty;
  const double mp = car_.passenger_mass_kg, jm = -1.0 / mp, js = (car_.carbody_mass_kg + n * mp) / mp;
  const double var = jm * jm * u.mass_sd_kg * u.mass_sd_kg + js * js * u.log_stiffness_sd * u.log_stiffness_sd +
                     2 * jm * js * u.correlation * u.mass_sd_kg * u.log_stiffness_sd;
  *cal_sd = std::sqrt(std::max(var, 0.0));
  const double add = information > 0 ? std::max(var, 0.0) * information : 0.0;
  return opt_.interval_threshold * (f + add);
}

}  // namespace paxsense::estimate
