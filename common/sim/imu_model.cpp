#include "common/sim/imu_model.hpp"

#include <algorithm>
#include <cmath>

namespace paxsense::sim {

ImuModel::ImuModel(const ImuModelOptions& opt, double fs_hz, std::uint64_t seed) : opt_(opt), rng_(seed) {
  // Noise bandwidth: the anti-alias filter passes up to Nyquist.
  accel_sigma_g_ = opt.accel_noise_ug_per_rthz * 1e-6 * std::sqrt(fs_hz / 2.0);
  gyro_sigma_dps_ = opt.gyro_noise_dps_per_rthz * std::sqrt(fs_hz / 2.0);
  for (double& b : bias_g_) b = opt.accel_bias_mg * 1e-3 * unit_(rng_);
}

double ImuModel::accel(int axis, double g) {
  double v = g + bias_g_[axis] + accel_sigma_g_ * unit_(rng_);
  v = std::clamp(v, -opt_.accel_full_scale_g, opt_.accel_full_scale_g);
  if (opt_.quantise) {
    const double lsb = opt_.accel_lsb_mg * 1e-3;
    v = std::round(v / lsb) * lsb;
  }
  return v;
}

double ImuModel::gyro(int, double dps) {
  double v = dps + gyro_sigma_dps_ * unit_(rng_);
  v = std::clamp(v, -opt_.gyro_full_scale_dps, opt_.gyro_full_scale_dps);
  if (opt_.quantise) {
    const double lsb = opt_.gyro_lsb_mdps * 1e-3;
    v = std::round(v / lsb) * lsb;
  }
  return v;
}

}  // namespace paxsense::sim
