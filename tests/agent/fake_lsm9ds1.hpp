#pragma once
// Test support: a register-level fake of the LSM9DS1 on an I²C bus. It answers WHO_AM_I, keeps
// the registers written to it, produces samples in real time at the ODR written to CTRL_REG1_G
// once the FIFO is enabled in continuous mode, holds at most 32 of them (the oldest overwritten,
// FIFO_SRC OVRN set), and pops one per read of the accelerometer output registers. Sample k:
// accel z = 1 g + 0.01 g·sin(2π·10 Hz·k/ODR), x = 0.02 g, y = −0.03 g; gyro (1, −2, 3) dps.

#include <array>
#include <cstdint>
#include <deque>
#include <mutex>

#include "agent/imu/i2c_bus.hpp"

namespace paxsense::testing {

class FakeLsm9ds1 : public agent::I2cBus {
 public:
  std::uint8_t who_am_i_ag = 0x68, who_am_i_mag = 0x3D;
  void write_reg(std::uint8_t addr, std::uint8_t reg, std::uint8_t value) override;
  void read_regs(std::uint8_t addr, std::uint8_t reg, std::uint8_t* out, std::size_t n) override;
  std::uint8_t reg(std::uint8_t addr, std::uint8_t r) const { return (addr == 0x6A ? ag_ : mag_)[r]; }
  std::uint64_t produced() const { return produced_; }
  std::uint64_t overwritten() const { return overwritten_; }

 private:
  struct Raw {
    std::int16_t g[3], a[3];
  };
  void produce();
  std::array<std::uint8_t, 256> ag_{}, mag_{};
  std::deque<Raw> fifo_;
  bool overrun_ = false;
  double last_t_ = -1;
  double owed_ = 0;
  std::uint64_t produced_ = 0, overwritten_ = 0;
};

}  // namespace paxsense::testing
