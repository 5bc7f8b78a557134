#pragma once
// Exact discrete-time form of the half-car for simulation at a fixed step h.
//
// State x = [y; ẏ] (2n). Inputs over one step are taken as first-order hold: the wheel heights
// move linearly from z_k to z_{k+1} (so ż_w is their constant slope) and an external vertical
// force F on the carbody at x_force moves linearly too. With Φ = e^{Ah},
// Γa = ∫₀ʰ e^{Aσ} dσ and Γb = ∫₀ʰ e^{Aσ}(h − σ) dσ (one matrix exponential of a 3-block
// matrix, Van Loan), the update is exact for such inputs:
//   x_{k+1} = Φ x_k + Γa B_z z_k + (Γb B_z + Γa B_dz) (z_{k+1} − z_k)/h + Γa B_f F_k + Γb B_f Ḟ_k
// Outputs (state only, no feed-through): vertical acceleration and pitch rate at the sensor.

#include <Eigen/Dense>

#include "common/vehicle/half_car.hpp"

namespace paxsense::vehicle {

class DiscreteHalfCar {
 public:
  DiscreteHalfCar(const HalfCarModel& model, double step_s, double sensor_x_m, double force_x_m);

  // Advances one step. z0, z1: wheel heights (m) at the start and end of the step;
  // f0, f1: external force (N) at the start and end.
  void step(const Eigen::Vector4d& z0, const Eigen::Vector4d& z1, double f0 = 0.0, double f1 = 0.0);
  // Vertical acceleration of the carbody at the sensor, m/s² (gravity not included).
  double sensor_acceleration() const;
  // Pitch rate at the sensor (rigid pitch plus local bending slope rate), rad/s.
  double sensor_pitch_rate() const;
  // Pitch angle at the sensor, rad.
  double sensor_pitch() const;
  const Eigen::VectorXd& state() const { return x_; }
  // Replaces the state (e.g. after a load change the previous state carries over).
  void set_state(const Eigen::VectorXd& x) { x_ = x; }

 private:
  double h_;
  Eigen::MatrixXd step_;  // [Φ | Γa·B_z | (Γb·B_z + Γa·B_dz)/h | Γa·B_f | Γb·B_f/h]
  Eigen::RowVectorXd acc_out_, rate_out_, pitch_out_;
  Eigen::VectorXd x_, u_;
};

}  // namespace paxsense::vehicle
