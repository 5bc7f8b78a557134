#include "common/vehicle/half_car.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace paxsense::vehicle {

HalfCarModel::HalfCarModel(const CarClass& car, double passengers) {
  if (car.model != VehicleModel::kHalfCar) throw std::invalid_argument("car class '" + car.name + "' is not a half_car class");
  if (!(passengers >= 0)) throw std::invalid_argument("passengers must be >= 0");
  modes_ = car.carbody_modes;
  length_ = car.carbody_length_m;
  lb_ = car.bogie_half_distance_m;
  lw_ = car.half_wheelbase_m;
  const double mp = passengers * car.passenger_mass_kg;
  mass_ = car.carbody_mass_kg + mp;
  const double pitch = car.carbody_pitch_inertia_kgm2 + mp * length_ * length_ / 12.0;
  ks_ = car.secondary_stiffness_N_per_m;
  if (car.secondary_type == SecondaryType::kAir) ks_ *= mass_ / car.carbody_mass_kg;
  const double cs = car.secondary_damping_Ns_per_m, kp = car.primary_stiffness_N_per_m, cp = car.primary_damping_Ns_per_m;

  for (int i = 1; i <= modes_ - 2; ++i) beam_.push_back(free_free_mode(i, length_));
  const int n = modes_ + 4;
  M_ = Eigen::MatrixXd::Zero(n, n);
  C_ = Eigen::MatrixXd::Zero(n, n);
  K_ = Eigen::MatrixXd::Zero(n, n);
  Dw_ = Eigen::MatrixXd::Zero(n, 4);
  Ddw_ = Eigen::MatrixXd::Zero(n, 4);
  M_(0, 0) = mass_;
  M_(1, 1) = pitch;
  for (int i = 0; i < modes_ - 2; ++i) {
    const double b4 = std::pow(beam_[i].beta, 4);
    M_(2 + i, 2 + i) = mass_;  // ∫ρA Y² = ρA·L = m
    K_(2 + i, 2 + i) = b4 * car.bending_stiffness_Nm2 * length_;
    C_(2 + i, 2 + i) = b4 * car.internal_damping_Nsm2 * length_;
  }
  for (int j = 0; j < 2; ++j) {
    const int zb = modes_ + 2 * j;
    M_(zb, zb) = car.bogie_mass_kg;
    M_(zb + 1, zb + 1) = car.bogie_pitch_inertia_kgm2;
    // Secondary: relative displacement e·y = z_bj − w(x_j).
    Eigen::VectorXd e = -body_point(bogie_x(j)).transpose();
    e(zb) += 1.0;
    K_ += ks_ * e * e.transpose();
    C_ += cs * e * e.transpose();
    // Primary, two wheelsets per bogie: wheel k's bogie point is z_bj + (x_k − x_j) θ_bj.
    for (int w = 0; w < 2; ++w) {
      const int k = 2 * j + w;
      const double dx = (w == 0 ? lw_ : -lw_);
      wheel_x_[k] = bogie_x(j) + dx;
      Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
      b(zb) = 1.0;
      b(zb + 1) = dx;
      K_ += kp * b * b.transpose();
      C_ += cp * b * b.transpose();
      Dw_.col(k) = kp * b;
      Ddw_.col(k) = cp * b;
    }
  }
}

Eigen::RowVectorXd HalfCarModel::body_point(double x) const {
  Eigen::RowVectorXd a = Eigen::RowVectorXd::Zero(modes_ + 4);
  a(0) = 1.0;
  a(1) = x;
  for (int i = 0; i < modes_ - 2; ++i) a(2 + i) = beam_[i].shape(x + length_ / 2);
  return a;
}

Eigen::RowVectorXd HalfCarModel::body_slope(double x) const {
  Eigen::RowVectorXd a = Eigen::RowVectorXd::Zero(modes_ + 4);
  a(1) = 1.0;
  for (int i = 0; i < modes_ - 2; ++i) a(2 + i) = beam_[i].slope(x + length_ / 2);
  return a;
}

std::vector<Mode> HalfCarModel::modes() const {
  const int n = dofs();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  const Eigen::MatrixXd Minv = M_.inverse();
  A.topRightCorner(n, n).setIdentity();
  A.bottomLeftCorner(n, n) = -Minv * K_;
  A.bottomRightCorner(n, n) = -Minv * C_;
  Eigen::EigenSolver<Eigen::MatrixXd> es(A);
  std::vector<Mode> out;
  for (int r = 0; r < 2 * n; ++r) {
    const std::complex<double> lam = es.eigenvalues()(r);
    if (lam.imag() < 0) continue;            // one of each conjugate pair
    if (lam.imag() == 0) continue;            // overdamped roots are not vibration modes
    Mode m;
    m.frequency_hz = std::abs(lam) / (2.0 * std::numbers::pi);
    m.damping_ratio = -lam.real() / std::abs(lam);
    // Name by where the kinetic energy of the mode shape sits.
    Eigen::VectorXcd v = es.eigenvectors().col(r).head(n);
    std::vector<double> e(n);
    for (int i = 0; i < n; ++i) e[i] = std::norm(v(i)) * M_(i, i);
    const int best = static_cast<int>(std::max_element(e.begin(), e.end()) - e.begin());
    if (best == 0) m.name = "carbody bounce";
    else if (best == 1) m.name = "carbody pitch";
    else if (best < modes_) m.name = "carbody bending " + std::to_string(best - 1);
    else {
      const int rel = best - modes_;
      const bool pitch = rel % 2 == 1;
      // In-phase or anti-phase motion of the two bogies.
      const std::complex<double> a = v(modes_ + (pitch ? 1 : 0)), b = v(modes_ + 2 + (pitch ? 1 : 0));
      const char* what = pitch ? "pitch" : "bounce";
      if (std::abs(a) > 3 * std::abs(b)) m.name = std::string("bogie 1 ") + what;
      else if (std::abs(b) > 3 * std::abs(a)) m.name = std::string("bogie 2 ") + what;
      else m.name = std::string("bogie ") + what + (std::real(a * std::conj(b)) >= 0 ? " (in phase)" : " (anti-phase)");
    }
    out.push_back(m);
  }
  std::sort(out.begin(), out.end(), [](const Mode& a, const Mode& b) { return a.frequency_hz < b.frequency_hz; });
  return out;
}

Eigen::Vector4cd HalfCarModel::wheel_to_displacement(double f_hz, double x) const {
  const double w = 2.0 * std::numbers::pi * f_hz;
  const std::complex<double> iw(0.0, w);
  Eigen::MatrixXcd Z = K_.cast<std::complex<double>>() - (w * w) * M_.cast<std::complex<double>>() + iw * C_.cast<std::complex<double>>();
  Eigen::MatrixXcd F = Dw_.cast<std::complex<double>>() + iw * Ddw_.cast<std::complex<double>>();
  Eigen::MatrixXcd Y = Z.partialPivLu().solve(F);
  Eigen::RowVectorXcd a = body_point(x).cast<std::complex<double>>();
  return (a * Y).transpose();
}

std::complex<double> HalfCarModel::track_to_displacement(double f_hz, double x, double v) const {
  const Eigen::Vector4cd h = wheel_to_displacement(f_hz, x);
  const double w = 2.0 * std::numbers::pi * f_hz;
  std::complex<double> sum = 0.0;
  for (int k = 0; k < 4; ++k) sum += h(k) * std::polar(1.0, -w * (wheel_x_[0] - wheel_x_[k]) / v);
  return sum;
}

double HalfCarModel::acceleration_psd(double f_hz, double x, double v, const track::TrackSpectrum& t) const {
  const double w = 2.0 * std::numbers::pi * f_hz;
  return std::norm(track_to_displacement(f_hz, x, v)) * w * w * w * w * t.temporal_hz(f_hz, v);
}

}  // namespace paxsense::vehicle
