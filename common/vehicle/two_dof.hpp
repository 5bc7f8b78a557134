#pragma once
// 2-DOF quarter car: carbody m_c on the secondary suspension (k_s, c_s) over a bogie m_b on
// the primary suspension (k_p, c_p), excited by the track height z_0.
//
// Equations of motion:
//   m_c z̈_c = −k_s (z_c − z_b) − c_s (ż_c − ż_b)
//   m_b z̈_b =  k_s (z_c − z_b) + c_s (ż_c − ż_b) − k_p (z_b − z_0) − c_p (ż_b − ż_0)
// Transfer function from track to carbody, derived from them:
//   H(s) = Z_c/Z_0 = (c_s s + k_s)(c_p s + k_p) / D(s)
//   D(s) = m_c m_b s⁴ + [m_c (c_s + c_p) + m_b c_s] s³ + [m_c (k_s + k_p) + m_b k_s + c_s c_p] s²
//          + (c_s k_p + c_p k_s) s + k_s k_p
// The source report prints the s³ and s² terms of D with wrong signs; this is the correct form
// (tests check it against a state-space model built directly from the equations).
// Passengers add n · passenger_mass_kg to m_c.

#include <complex>

#include <Eigen/Dense>

#include "common/vehicle/car_class.hpp"

namespace paxsense::vehicle {

class TwoDofModel {
 public:
  // Uses the carbody/bogie masses and suspensions of any car class.
  TwoDofModel(const CarClass& car, double passengers);
  std::complex<double> transfer(double f_hz) const;  // H(j2πf)
  // State-space form x = [z_c, z_b, ż_c, ż_b], input u = [z_0, ż_0].
  Eigen::Matrix4d A() const;
  Eigen::Matrix<double, 4, 2> B() const;
  double carbody_mass_kg() const { return mc_; }

 private:
  double mc_, mb_, ks_, cs_, kp_, cp_;
};

}  // namespace paxsense::vehicle
