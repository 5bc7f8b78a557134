#pragma once
// A model of an LSM9DS1-like accelerometer/gyro: white noise, a constant bias per axis,
// full-scale clipping and 16-bit quantisation. Deterministic by seed.

#include <cstdint>
#include <random>

namespace paxsense::sim {

struct ImuModelOptions {
  double accel_noise_ug_per_rthz = 150.0;  // white noise density, µg/√Hz (0 = none)
  double accel_bias_mg = 20.0;             // std of the constant per-axis bias, mg
  double accel_full_scale_g = 2.0;         // ±2 g
  double accel_lsb_mg = 0.061;             // 16-bit at ±2 g
  double gyro_noise_dps_per_rthz = 0.01;
  double gyro_full_scale_dps = 245.0;
  double gyro_lsb_mdps = 8.75;
  bool quantise = true;
};

class ImuModel {
 public:
  ImuModel(const ImuModelOptions& opt, double fs_hz, std::uint64_t seed);
  // Measured acceleration (g) for the true specific force (g) on `axis` 0..2.
  double accel(int axis, double true_g);
  // Measured angular rate (dps) for the true rate (dps).
  double gyro(int axis, double true_dps);

 private:
  ImuModelOptions opt_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> unit_{0.0, 1.0};
  double accel_sigma_g_, gyro_sigma_dps_;
  double bias_g_[3];
};

}  // namespace paxsense::sim
