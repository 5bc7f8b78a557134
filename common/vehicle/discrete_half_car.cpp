#include "common/vehicle/discrete_half_car.hpp"

#include <unsupported/Eigen/MatrixFunctions>

namespace paxsense::vehicle {

DiscreteHalfCar::DiscreteHalfCar(const HalfCarModel& model, double h, double sensor_x, double force_x) : h_(h) {
  const int n = model.dofs();
  const int s = 2 * n;
  const Eigen::MatrixXd Minv = model.M().inverse();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(s, s);
  A.topRightCorner(n, n).setIdentity();
  A.bottomLeftCorner(n, n) = -Minv * model.K();
  A.bottomRightCorner(n, n) = -Minv * model.C();
  Eigen::MatrixXd Bz = Eigen::MatrixXd::Zero(s, 4), Bdz = Eigen::MatrixXd::Zero(s, 4);
  Bz.bottomRows(n) = Minv * model.Dw();
  Bdz.bottomRows(n) = Minv * model.Ddw();
  Eigen::VectorXd Bf = Eigen::VectorXd::Zero(s);
  Bf.tail(n) = Minv * model.body_point(force_x).transpose();

  // Van Loan: exp([[A, I, 0], [0, 0, I], [0, 0, 0]]·h) = [[Φ, Γa, Γb], …].
  Eigen::MatrixXd big = Eigen::MatrixXd::Zero(3 * s, 3 * s);
  big.block(0, 0, s, s) = A * h;
  big.block(0, s, s, s) = Eigen::MatrixXd::Identity(s, s) * h;
  big.block(s, 2 * s, s, s) = Eigen::MatrixXd::Identity(s, s) * h;
  const Eigen::MatrixXd E = big.exp();
  const Eigen::MatrixXd Ga = E.block(0, s, s, s);
  const Eigen::MatrixXd Gb = E.block(0, 2 * s, s, s);
  // One matrix for the whole update: x' = step_ · [x; z0; z1 − z0; F0; F1 − F0].
  step_.resize(s, s + 10);
  step_.leftCols(s) = E.block(0, 0, s, s);
  step_.middleCols(s, 4) = Ga * Bz;
  step_.middleCols(s + 4, 4) = (Gb * Bz + Ga * Bdz) / h;
  step_.col(s + 8) = Ga * Bf;
  step_.col(s + 9) = Gb * Bf / h;
  u_ = Eigen::VectorXd::Zero(s + 10);

  // Acceleration output: a(x)·ÿ with ÿ = M⁻¹(−K y − C ẏ) on the body rows (D_w is zero there).
  const Eigen::RowVectorXd a = model.body_point(sensor_x);
  acc_out_ = Eigen::RowVectorXd::Zero(s);
  acc_out_.head(n) = -a * Minv * model.K();
  acc_out_.tail(n) = -a * Minv * model.C();
  rate_out_ = Eigen::RowVectorXd::Zero(s);
  rate_out_.tail(n) = model.body_slope(sensor_x);
  pitch_out_ = Eigen::RowVectorXd::Zero(s);
  pitch_out_.head(n) = model.body_slope(sensor_x);
  x_ = Eigen::VectorXd::Zero(s);
}

void DiscreteHalfCar::step(const Eigen::Vector4d& z0, const Eigen::Vector4d& z1, double f0, double f1) {
  const Eigen::Index s = x_.size();
  u_.head(s) = x_;
  u_.segment<4>(s) = z0;
  u_.segment<4>(s + 4) = z1 - z0;
  u_(s + 8) = f0;
  u_(s + 9) = f1 - f0;
  x_.noalias() = step_ * u_;
}

double DiscreteHalfCar::sensor_acceleration() const { return acc_out_.dot(x_); }
double DiscreteHalfCar::sensor_pitch_rate() const { return rate_out_.dot(x_); }
double DiscreteHalfCar::sensor_pitch() const { return pitch_out_.dot(x_); }

}  // namespace paxsense::vehicle
