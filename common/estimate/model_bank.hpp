#pragma once
// Everything about the estimator's model that does not depend on the measured spectrum,
// precomputed once per (car class, sensor position, Welch grid, band):
//   - the four per-wheelset responses H_k(f; n) of carbody acceleration at the sensor to track
//     height (half-car model), on a fine frequency grid (R points per Welch bin, ±kKernelBins
//     bins beyond the band) and a passenger grid (0 … max_passengers in steps of n_step);
//   - the Hann window's spectral kernel at the fine-grid offsets, which turns a model PSD into
//     the expected value of the Welch estimate (the wheel-delay comb is as fine as the bins).
// Immutable after construction, shareable between threads. Building one takes about a second
// for the default car (151 × ~450 complex 10×10 solves); get_model_bank() caches them.

#include <complex>
#include <memory>
#include <string>
#include <vector>

#include "common/vehicle/car_class.hpp"

namespace paxsense::estimate {

struct BankKey {
  std::string car_class_json;  // the full class (calibrated values included)
  double position_m = 0;
  double fs_hz = 100;
  std::size_t nperseg = 1024;
  double band_low_hz = 6.0;
  double band_high_hz = 16.0;
  bool operator<(const BankKey& o) const;
};

class ModelBank {
 public:
  static constexpr int kFine = 4;        // fine points per Welch bin
  static constexpr int kKernelBins = 4;  // kernel half-width in bins

  // Load grid 0 … max_passengers in steps of n_step.
  ModelBank(const CarClass& car, const BankKey& key, double max_passengers = 300, double n_step = 2);
  // Load grid n_lo, n_lo + n_step, … (count ≥ 2 points): a small bank for known loads (calibration),
  // or a grid reaching below an empty car (n_lo < 0, down to a third of the carbody mass in
  // passengers): a negative load is the car lighter by that many passengers' mass.
  ModelBank(const CarClass& car, const BankKey& key, double n_lo, double n_step, std::size_t count);

  const CarClass& car() const { return car_; }
  std::size_t bin_lo() const { return bin_lo_; }  // first Welch bin of the band
  std::size_t bin_hi() const { return bin_hi_; }  // last Welch bin of the band (inclusive)
  double df() const { return df_; }
  std::size_t fine_size() const { return fine_f_.size(); }
  double fine_f(std::size_t j) const { return fine_f_[j]; }
  double max_passengers() const { return n_max_; }
  // Interpolated per-wheel responses at fine point j for n passengers: out[0..3].
  void responses(double n, std::size_t j, std::complex<double>* out) const;
  // Contiguous responses for all fine points at grid index g: H[j*4 + k].
  const std::complex<double>* grid_row(std::size_t g) const { return &h_[g * fine_f_.size() * 4]; }
  std::size_t grid_size() const { return grid_n_; }
  double n_step() const { return n_step_; }
  double n_lo() const { return n_lo_; }
  const std::vector<double>& kernel() const { return kernel_; }  // 2·kKernelBins·kFine + 1 taps
  double wheel_offset(int k) const { return wheel_dx_[k]; }      // x_0 − x_k, m

 private:
  CarClass car_;
  std::size_t bin_lo_, bin_hi_;
  double df_, n_max_, n_step_, n_lo_ = 0;
  std::size_t grid_n_;
  std::vector<double> fine_f_;
  std::vector<std::complex<double>> h_;  // [grid][fine][wheel]
  std::vector<double> kernel_;
  double wheel_dx_[4];
};

// A bank's load grid: count loads from lo in steps of step. The default is the estimator's
// range, 0 … kMaxPassengers; speed tables use a wider one (kTableLoads, speed_table.hpp).
inline constexpr double kMaxPassengers = 300;
struct LoadGrid {
  double lo = 0, step = 2;
  std::size_t count = 151;
};

// Shared, cached banks (thread-safe), one per key and load grid.
std::shared_ptr<const ModelBank> get_model_bank(const CarClass& car, const BankKey& key, const LoadGrid& grid = {});

}  // namespace paxsense::estimate
