#pragma once
// A register-oriented I²C bus: what the IMU driver needs and nothing more. LinuxI2cBus talks to
// /dev/i2c-N through i2c-dev (one combined write-register/read transaction per read, I2C_RDWR);
// tests use a register-level fake device instead.
// Errors: std::runtime_error with the device, address, register and errno text.

#include <cstddef>
#include <cstdint>
#include <string>

namespace paxsense::agent {

class I2cBus {
 public:
  virtual ~I2cBus() = default;
  virtual void write_reg(std::uint8_t addr, std::uint8_t reg, std::uint8_t value) = 0;
  // n bytes starting at reg (the device auto-increments when configured to).
  virtual void read_regs(std::uint8_t addr, std::uint8_t reg, std::uint8_t* out, std::size_t n) = 0;
  std::uint8_t read_reg(std::uint8_t addr, std::uint8_t reg) {
    std::uint8_t v = 0;
    read_regs(addr, reg, &v, 1);
    return v;
  }
};

// "0x6a": how addresses, registers and register values are named in errors.
std::string hex_byte(unsigned v);

class LinuxI2cBus : public I2cBus {
 public:
  explicit LinuxI2cBus(const std::string& device);  // "/dev/i2c-1"; throws when it cannot open
  ~LinuxI2cBus() override;
  LinuxI2cBus(const LinuxI2cBus&) = delete;
  LinuxI2cBus& operator=(const LinuxI2cBus&) = delete;
  void write_reg(std::uint8_t addr, std::uint8_t reg, std::uint8_t value) override;
  void read_regs(std::uint8_t addr, std::uint8_t reg, std::uint8_t* out, std::size_t n) override;

 private:
  std::string device_;
  int fd_ = -1;
};

}  // namespace paxsense::agent
