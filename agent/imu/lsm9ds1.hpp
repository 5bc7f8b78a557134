#pragma once
// The LSM9DS1 (Sense HAT) over I²C: accelerometer + gyroscope at 0x6A (WHO_AM_I 0x68), whose
// 32-sample FIFO is read in bursts, and the magnetometer at 0x1C (WHO_AM_I 0x3D), read once per
// burst. Register numbers and bit fields from ST's LSM9DS1 datasheet (DocID025715).
//
// Configuration: gyro + accel at a common ODR of 119, 238, 476 or 952 Hz (CTRL_REG1_G), accel
// ±2 g (0.061 mg/LSB) with its anti-alias filter chosen by bandwidth (CTRL_REG6_XL BW_XL, with
// BW_SCAL_ODR set), gyro ±245 dps (8.75 mdps/LSB), block data update and address
// auto-increment (CTRL_REG8), FIFO in continuous mode (FIFO_CTRL FMODE=110, CTRL_REG9 FIFO_EN);
// magnetometer continuous at 10 Hz, ±4 gauss (0.14 mgauss/LSB).
// read_fifo() takes every sample the FIFO holds (FIFO_SRC FSS) and reports an overrun (OVRN:
// the FIFO filled and the oldest samples were overwritten) so the caller can count drops.
// Run the bus at 400 kHz (dtparam=i2c_arm_baudrate=400000 on a Raspberry Pi): a burst of 32
// samples is 64 register reads of 6 bytes, about 10 ms at 400 kHz and 40 ms at 100 kHz.
// Errors: std::runtime_error (a wrong WHO_AM_I names the address and the value found).

#include <cstdint>
#include <vector>

#include "agent/imu/i2c_bus.hpp"
#include "common/io/imu_sample.hpp"

namespace paxsense::agent {

struct Lsm9ds1Options {
  int odr_hz = 119;          // 119 | 238 | 476 | 952
  int accel_bw_hz = 50;      // anti-alias filter: 50 | 105 | 211 | 408
  std::uint8_t ag_address = 0x6A;
  std::uint8_t mag_address = 0x1C;
  bool magnetometer = true;
};

namespace lsm9ds1 {
inline constexpr std::uint8_t kWhoAmI = 0x0F, kWhoAmIAg = 0x68, kWhoAmIMag = 0x3D;
inline constexpr std::uint8_t kCtrlReg1G = 0x10, kOutXLG = 0x18, kCtrlReg6XL = 0x20, kCtrlReg8 = 0x22, kCtrlReg9 = 0x23;
inline constexpr std::uint8_t kOutXLXL = 0x28, kFifoCtrl = 0x2E, kFifoSrc = 0x2F;
inline constexpr std::uint8_t kCtrlReg1M = 0x20, kCtrlReg2M = 0x21, kCtrlReg3M = 0x22, kOutXLM = 0x28;
inline constexpr double kAccelGPerLsb = 0.061e-3, kGyroDpsPerLsb = 8.75e-3, kMagUtPerLsb = 0.014;
// ODR code (bits 7:5 of CTRL_REG1_G) for a rate; 0 when unsupported.
std::uint8_t odr_code(int hz);
std::uint8_t bw_code(int hz);  // BW_XL bits 1:0; 0xFF when unsupported
}  // namespace lsm9ds1

class Lsm9ds1 {
 public:
  Lsm9ds1(I2cBus& bus, const Lsm9ds1Options& opt);
  // Checks WHO_AM_I of both parts, resets and configures them. Throws std::runtime_error.
  void init();
  // Appends the samples waiting in the FIFO (time_s left 0: the caller stamps them); sets
  // *overrun when the FIFO overflowed since the last read. Returns how many were appended.
  std::size_t read_fifo(std::vector<ImuSample>* out, bool* overrun);
  const Lsm9ds1Options& options() const { return opt_; }

 private:
  I2cBus& bus_;
  Lsm9ds1Options opt_;
};

}  // namespace paxsense::agent
