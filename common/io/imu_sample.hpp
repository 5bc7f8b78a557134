#pragma once
// One IMU reading as the whole pipeline sees it.
//
// Units follow the CSV log contract (DESIGN.md): time in seconds, acceleration in g
// (the vertical axis z includes +1 g of gravity), angular rate in degrees per second,
// magnetic field in microtesla. Gyro and magnetometer are optional; has_gyro / has_mag
// say whether the values are meaningful.

namespace paxsense {

inline constexpr double kStandardGravity = 9.80665;  // m/s² per g

struct ImuSample {
  double time_s = 0.0;
  double accel_g[3] = {0.0, 0.0, 0.0};    // x, y, z
  double gyro_dps[3] = {0.0, 0.0, 0.0};   // valid when has_gyro
  double mag_ut[3] = {0.0, 0.0, 0.0};     // valid when has_mag
  bool has_gyro = false;
  bool has_mag = false;
};

}  // namespace paxsense
