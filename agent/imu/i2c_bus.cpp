#include "agent/imu/i2c_bus.hpp"

#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace paxsense::agent {

std::string hex_byte(unsigned v) {
  static const char* d = "0123456789abcdef";
  return std::string("0x") + d[(v >> 4) & 15] + d[v & 15];
}

LinuxI2cBus::LinuxI2cBus(const std::string& device) : device_(device) {
  fd_ = ::open(device.c_str(), O_RDWR | O_CLOEXEC);
  if (fd_ < 0) throw std::runtime_error("cannot open I2C bus " + device + ": " + std::strerror(errno));
}

LinuxI2cBus::~LinuxI2cBus() {
  if (fd_ >= 0) ::close(fd_);
}

void LinuxI2cBus::write_reg(std::uint8_t addr, std::uint8_t reg, std::uint8_t value) {
  std::uint8_t buf[2] = {reg, value};
  i2c_msg msg{addr, 0, 2, buf};
  i2c_rdwr_ioctl_data data{&msg, 1};
  if (::ioctl(fd_, I2C_RDWR, &data) < 0)
    throw std::runtime_error("I2C write " + device_ + " addr " + hex_byte(addr) + " reg " + hex_byte(reg) + ": " + std::strerror(errno));
}

void LinuxI2cBus::read_regs(std::uint8_t addr, std::uint8_t reg, std::uint8_t* out, std::size_t n) {
  i2c_msg msgs[2] = {{addr, 0, 1, &reg}, {addr, I2C_M_RD, static_cast<std::uint16_t>(n), out}};
  i2c_rdwr_ioctl_data data{msgs, 2};
  if (::ioctl(fd_, I2C_RDWR, &data) < 0)
    throw std::runtime_error("I2C read " + device_ + " addr " + hex_byte(addr) + " reg " + hex_byte(reg) + ": " + std::strerror(errno));
}

}  // namespace paxsense::agent
