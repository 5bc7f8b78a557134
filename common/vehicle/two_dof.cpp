#include "common/vehicle/two_dof.hpp"

#include <numbers>
#include <stdexcept>

namespace paxsense::vehicle {

TwoDofModel::TwoDofModel(const CarClass& car, double passengers) {
  if (!(passengers >= 0)) throw std::invalid_argument("passengers must be >= 0");
  mc_ = car.carbody_mass_kg + passengers * car.passenger_mass_kg;
  mb_ = car.bogie_mass_kg;
  ks_ = car.secondary_stiffness_N_per_m;
  if (car.secondary_type == SecondaryType::kAir) ks_ *= mc_ / car.carbody_mass_kg;
  cs_ = car.secondary_damping_Ns_per_m;
  kp_ = car.primary_stiffness_N_per_m;
  cp_ = car.primary_damping_Ns_per_m;
}

std::complex<double> TwoDofModel::transfer(double f_hz) const {
  const std::complex<double> s(0.0, 2.0 * std::numbers::pi * f_hz);
  const std::complex<double> num = (cs_ * s + ks_) * (cp_ * s + kp_);
  const std::complex<double> den = mc_ * mb_ * s * s * s * s + (mc_ * (cs_ + cp_) + mb_ * cs_) * s * s * s +
                                   (mc_ * (ks_ + kp_) + mb_ * ks_ + cs_ * cp_) * s * s + (cs_ * kp_ + cp_ * ks_) * s + ks_ * kp_;
  return num / den;
}

Eigen::Matrix4d TwoDofModel::A() const {
  Eigen::Matrix4d a = Eigen::Matrix4d::Zero();
  a(0, 2) = 1;
  a(1, 3) = 1;
  a(2, 0) = -ks_ / mc_;
  a(2, 1) = ks_ / mc_;
  a(2, 2) = -cs_ / mc_;
  a(2, 3) = cs_ / mc_;
  a(3, 0) = ks_ / mb_;
  a(3, 1) = -(ks_ + kp_) / mb_;
  a(3, 2) = cs_ / mb_;
  a(3, 3) = -(cs_ + cp_) / mb_;
  return a;
}

Eigen::Matrix<double, 4, 2> TwoDofModel::B() const {
  Eigen::Matrix<double, 4, 2> b = Eigen::Matrix<double, 4, 2>::Zero();
  b(3, 0) = kp_ / mb_;
  b(3, 1) = cp_ / mb_;
  return b;
}

}  // namespace paxsense::vehicle
