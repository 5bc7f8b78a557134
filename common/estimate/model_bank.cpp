#include "common/estimate/model_bank.hpp"

#include <cmath>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numbers>
#include <stdexcept>
#include <tuple>

#include "common/dsp/window.hpp"
#include "common/vehicle/half_car.hpp"

namespace paxsense::estimate {

bool BankKey::operator<(const BankKey& o) const {
  return std::tie(car_class_json, position_m, fs_hz, nperseg, band_low_hz, band_high_hz) <
         std::tie(o.car_class_json, o.position_m, o.fs_hz, o.nperseg, o.band_low_hz, o.band_high_hz);
}

ModelBank::ModelBank(const CarClass& car, const BankKey& key, double max_passengers, double n_step)
    : ModelBank(car, key, 0.0, n_step, static_cast<std::size_t>(std::floor(max_passengers / n_step)) + 1) {}

namespace {

// The car with n passengers; n < 0 is the car lighter by |n| passengers' mass, its pitch inertia
// and air springs following the mass as they do for passengers (the table's margin below an empty
// car: speed_table.hpp).
vehicle::HalfCarModel model_at_load(const CarClass& car, double n) {
  if (n >= 0) return vehicle::HalfCarModel(car, n);
  CarClass lighter = car;
  const double dm = n * car.passenger_mass_kg;
  lighter.carbody_mass_kg += dm;
  lighter.carbody_pitch_inertia_kgm2 += dm * car.carbody_length_m * car.carbody_length_m / 12.0;
  if (car.secondary_type == SecondaryType::kAir) lighter.secondary_stiffness_N_per_m *= lighter.carbody_mass_kg / car.carbody_mass_kg;
  return vehicle::HalfCarModel(lighter, 0.0);
}

// Spectral kernel of the periodic Hann window of n points: |W(δ)|² at δ = i/kFine bins,
// normalised to sum 1. The same for every bank on that Welch grid, so computed once per n
// (33 taps × n complex exponentials: for n = 1024 a good part of a small bank's construction,
// which calibrate() does for every labelled ride at every trial).
std::vector<double> hann_kernel(std::size_t n) {
  static std::mutex mu;
  static std::map<std::size_t, std::vector<double>> cache;
  std::lock_guard l(mu);
  if (auto it = cache.find(n); it != cache.end()) return it->second;
  const auto win = dsp::hann_periodic(n);
  constexpr int taps = 2 * ModelBank::kKernelBins * ModelBank::kFine + 1;
  std::vector<double> kernel(taps);
  double sum = 0;
  for (int i = 0; i < taps; ++i) {
    const double delta = static_cast<double>(i - ModelBank::kKernelBins * ModelBank::kFine) / ModelBank::kFine;
    std::complex<double> acc = 0;
    for (std::size_t t = 0; t < win.size(); ++t)
      acc += win[t] * std::polar(1.0, -2 * std::numbers::pi * delta * static_cast<double>(t) / static_cast<double>(win.size()));
    kernel[i] = std::norm(acc);
    sum += kernel[i];
  }
  for (double& k : kernel) k /= sum;
  return cache.emplace(n, std::move(kernel)).first->second;
}

}  // namespace

ModelBank::ModelBank(const CarClass& car, const BankKey& key, double n_lo, double n_step, std::size_t count)
    : car_(car), n_step_(n_step), n_lo_(n_lo) {
  // Below an empty car by at most a third of its carbody mass.
  if (count < 2 || !(n_step > 0) || !(n_lo * car.passenger_mass_kg >= -car.carbody_mass_kg / 3))
    throw std::invalid_argument("model bank: bad load grid");
  n_max_ = n_lo + n_step * static_cast<double>(count - 1);
  if (car.model != VehicleModel::kHalfCar) throw std::invalid_argument("the estimator needs a half_car car class");
  df_ = key.fs_hz / static_cast<double>(key.nperseg);
  bin_lo_ = static_cast<std::size_t>(std::ceil(key.band_low_hz / df_));
  bin_hi_ = static_cast<std::size_t>(std::floor(key.band_high_hz / df_));
  if (bin_lo_ < static_cast<std::size_t>(kKernelBins) + 1 || bin_hi_ + kKernelBins >= key.nperseg / 2)
    throw std::invalid_argument("estimator band too close to 0 Hz or Nyquist");
  // Fine grid: bins bin_lo − K … bin_hi + K at spacing df/R.
  const double f0 = (static_cast<double>(bin_lo_) - kKernelBins) * df_;
  const std::size_t m = (bin_hi_ - bin_lo_ + 2 * kKernelBins) * kFine + 1;
  fine_f_.resize(m);
  for (std::size_t j = 0; j < m; ++j) fine_f_[j] = f0 + static_cast<double>(j) * df_ / kFine;
  grid_n_ = count;
  h_.resize(grid_n_ * m * 4);
  for (std::size_t g = 0; g < grid_n_; ++g) {
    const vehicle::HalfCarModel model = model_at_load(car, n_lo_ + static_cast<double>(g) * n_step_);
    for (std::size_t j = 0; j < m; ++j) {
      const double w = 2 * std::numbers::pi * fine_f_[j];
      const Eigen::Vector4cd h = model.wheel_to_displacement(fine_f_[j], key.position_m) * (-w * w);
      for (int k = 0; k < 4; ++k) h_[(g * m + j) * 4 + k] = h(k);
    }
    if (g == 0)
      for (int k = 0; k < 4; ++k) wheel_dx_[k] = model.wheel_x(0) - model.wheel_x(k);
  }
  kernel_ = hann_kernel(key.nperseg);
}

void ModelBank::responses(double n, std::size_t j, std::complex<double>* out) const {
  double u = std::clamp((n - n_lo_) / n_step_, 0.0, static_cast<double>(grid_n_ - 1));
  std::size_t g = static_cast<std::size_t>(u);
  if (g >= grid_n_ - 1) g = grid_n_ - 2;
  const double t = u - static_cast<double>(g);
  const std::size_t m = fine_f_.size();
  const std::complex<double>* a = &h_[(g * m + j) * 4];
  const std::complex<double>* b = &h_[((g + 1) * m + j) * 4];
  for (int k = 0; k < 4; ++k) out[k] = a[k] + t * (b[k] - a[k]);
}

std::shared_ptr<const ModelBank> get_model_bank(const CarClass& car, const BankKey& key, const LoadGrid& grid) {
  static std::mutex mu;
  static std::map<std::tuple<BankKey, double, double, std::size_t>, std::shared_ptr<const ModelBank>> cache;
  const auto k = std::make_tuple(key, grid.lo, grid.step, grid.count);
  std::lock_guard l(mu);
  auto it = cache.find(k);
  if (it != cache.end()) return it->second;
  auto bank = std::make_shared<const ModelBank>(car, key, grid.lo, grid.step, grid.count);
  if (cache.size() > 64) cache.clear();
  cache.emplace(k, bank);
  return bank;
}

}  // namespace paxsense::estimate
