#pragma once
// Multi-DOF half-car model (Zhou et al. 2009, as in the source report's appendix).
//
// Degrees of freedom y (n = modes + 4):
//   0            carbody bounce z_c (m)
//   1            carbody pitch θ_c (rad), positive raising end 1 (the leading end, x > 0)
//   2 … modes−1  flexible mode coordinates q_3 … q_modes (m), shapes of beam_modes.hpp
//   modes, +1    bogie 1 (under end 1, x = +l_b) bounce and pitch
//   modes+2, +3  bogie 2 (x = −l_b) bounce and pitch
// Positions x are along the body from its centre, positive towards end 1; the car travels
// towards +x, so wheelset k sits at x_k = +l_b+l_w, +l_b−l_w, −l_b+l_w, −l_b−l_w and, on one
// track at speed V, sees the profile τ_k = (x_0 − x_k)/V later than the leading wheelset.
// Carbody vertical displacement: w(x) = z_c + x θ_c + Σ Y_i(x + L/2) q_i.
//
//   M ÿ + C ẏ + K y = D_w z_w + D_dw ż_w      (z_w: the four wheelset heights, m)
//
// Passengers (mass_kg each, from the car class) are spread uniformly along the body: they add
// to the bounce and modal masses and n·m_p·L²/12 to the pitch inertia. Air secondary springs
// with levelling valves scale k_s with the load they carry, k_s(n) = k_s0 · m(n)/m(0), so the
// rigid bounce frequency barely moves while the bending modes still fall with load.
//
// Immutable after construction; safe to share between threads.

#include <complex>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "common/track/track_psd.hpp"
#include "common/vehicle/beam_modes.hpp"
#include "common/vehicle/car_class.hpp"

namespace paxsense::vehicle {

struct Mode {
  std::string name;
  double frequency_hz = 0.0;  // undamped natural frequency |λ|/2π
  double damping_ratio = 0.0;
};

class HalfCarModel {
 public:
  // Throws std::invalid_argument if the class is not a half_car class or passengers < 0.
  HalfCarModel(const CarClass& car, double passengers);

  int dofs() const { return static_cast<int>(M_.rows()); }
  int body_modes() const { return modes_; }
  const Eigen::MatrixXd& M() const { return M_; }
  const Eigen::MatrixXd& C() const { return C_; }
  const Eigen::MatrixXd& K() const { return K_; }
  const Eigen::MatrixXd& Dw() const { return Dw_; }    // n × 4
  const Eigen::MatrixXd& Ddw() const { return Ddw_; }  // n × 4
  double wheel_x(int k) const { return wheel_x_[k]; }
  double length_m() const { return length_; }
  double bogie_x(int j) const { return j == 0 ? lb_ : -lb_; }
  double total_mass_kg() const { return mass_; }
  double secondary_stiffness() const { return ks_; }

  // Row vector a(x): w(x) = a(x)·y (zeros beyond the body DOFs).
  Eigen::RowVectorXd body_point(double x_m) const;
  // Row vector of the pitch-rate sensitivity at x: dw/dx = a'(x)·y.
  Eigen::RowVectorXd body_slope(double x_m) const;

  // Modes from the eigenvalues of the first-order state matrix, ascending in frequency.
  std::vector<Mode> modes() const;

  // Complex response of the displacement at x to one track at speed V: W(ω)/Z(ω), four wheels
  // combined with their delays. Multiply by −ω² for acceleration.
  std::complex<double> track_to_displacement(double f_hz, double x_m, double speed_mps) const;
  // Per-wheel displacement responses at x (no delays): H_k(ω) = a(x) (K − ω²M + iωC)⁻¹ (D_w + iωD_dw) e_k.
  Eigen::Vector4cd wheel_to_displacement(double f_hz, double x_m) const;
  // One-sided vertical-acceleration PSD at x, (m/s²)²/Hz.
  double acceleration_psd(double f_hz, double x_m, double speed_mps, const track::TrackSpectrum& t) const;

 private:
  int modes_;
  double length_, lb_, lw_, mass_, ks_;
  std::vector<BeamMode> beam_;
  double wheel_x_[4];
  Eigen::MatrixXd M_, C_, K_, Dw_, Ddw_;
};

}  // namespace paxsense::vehicle
