#include "agent/imu/lsm9ds1.hpp"

#include <chrono>
#include <stdexcept>
#include <thread>
#include <string>

namespace paxsense::agent {

namespace lsm9ds1 {
std::uint8_t odr_code(int hz) {
  switch (hz) {
    case 119: return 3;
    case 238: return 4;
    case 476: return 5;
    case 952: return 6;
    default: return 0;
  }
}
std::uint8_t bw_code(int hz) {
  switch (hz) {
    case 408: return 0;
    case 211: return 1;
    case 105: return 2;
    case 50: return 3;
    default: return 0xFF;
  }
}
}  // namespace lsm9ds1

using namespace lsm9ds1;

namespace {
double s16(const std::uint8_t* b) { return static_cast<double>(static_cast<std::int16_t>(static_cast<std::uint16_t>(b[0] | (b[1] << 8)))); }
}  // namespace

Lsm9ds1::Lsm9ds1(I2cBus& bus, const Lsm9ds1Options& opt) : bus_(bus), opt_(opt) {
  if (!odr_code(opt.odr_hz)) throw std::runtime_error("LSM9DS1: ODR " + std::to_string(opt.odr_hz) + " Hz unsupported (119, 238, 476, 952)");
  if (bw_code(opt.accel_bw_hz) == 0xFF)
    throw std::runtime_error("LSM9DS1: accel bandwidth " + std::to_string(opt.accel_bw_hz) + " Hz unsupported (50, 105, 211, 408)");
}

void Lsm9ds1::init() {
  const std::uint8_t who = bus_.read_reg(opt_.ag_address, kWhoAmI);
  if (who != kWhoAmIAg)
    throw std::runtime_error("LSM9DS1: no accelerometer/gyro at " + hex_byte(opt_.ag_address) + " (WHO_AM_I " + hex_byte(who) + ", expected 0x68)");
  if (opt_.magnetometer) {
    const std::uint8_t m = bus_.read_reg(opt_.mag_address, kWhoAmI);
    if (m != kWhoAmIMag)
      throw std::runtime_error("LSM9DS1: no magnetometer at " + hex_byte(opt_.mag_address) + " (WHO_AM_I " + hex_byte(m) + ", expected 0x3d)");
  }
  bus_.write_reg(opt_.ag_address, kCtrlReg8, 0x05);          // SW_RESET, keep IF_ADD_INC
  std::this_thread::sleep_for(std::chrono::milliseconds(10));
  bus_.write_reg(opt_.ag_address, kCtrlReg8, 0x44);          // BDU | IF_ADD_INC
  const std::uint8_t odr = static_cast<std::uint8_t>(odr_code(opt_.odr_hz) << 5);
  bus_.write_reg(opt_.ag_address, kCtrlReg1G, odr);          // gyro on at ODR, ±245 dps
  bus_.write_reg(opt_.ag_address, kCtrlReg6XL, static_cast<std::uint8_t>(odr | 0x04 | bw_code(opt_.accel_bw_hz)));  // ±2 g, BW_SCAL_ODR
  bus_.write_reg(opt_.ag_address, kFifoCtrl, 0x00);          // bypass: clears the FIFO
  bus_.write_reg(opt_.ag_address, kCtrlReg9, 0x02);          // FIFO_EN
  bus_.write_reg(opt_.ag_address, kFifoCtrl, 0xC0);          // continuous mode
  if (opt_.magnetometer) {
    bus_.write_reg(opt_.mag_address, kCtrlReg1M, 0x10 | 0x80);  // 10 Hz, temperature compensation
    bus_.write_reg(opt_.mag_address, kCtrlReg2M, 0x00);         // ±4 gauss
    bus_.write_reg(opt_.mag_address, kCtrlReg3M, 0x00);         // continuous conversion
  }
}

std::size_t Lsm9ds1::read_fifo(std::vector<ImuSample>* out, bool* overrun) {
  const std::uint8_t src = bus_.read_reg(opt_.ag_address, kFifoSrc);
  *overrun = (src & 0x40) != 0;
  const std::size_t n = src & 0x3F;
  double mag[3] = {0, 0, 0};
  if (opt_.magnetometer && n > 0) {
    std::uint8_t m[6];
    bus_.read_regs(opt_.mag_address, static_cast<std::uint8_t>(kOutXLM | 0x80), m, 6);  // MSB set: auto-increment
    for (int i = 0; i < 3; ++i) mag[i] = s16(m + 2 * i) * kMagUtPerLsb;
  }
  for (std::size_t k = 0; k < n; ++k) {
    std::uint8_t g[6], a[6];
    bus_.read_regs(opt_.ag_address, kOutXLG, g, 6);   // gyro first: reading the accel completes the FIFO set
    bus_.read_regs(opt_.ag_address, kOutXLXL, a, 6);
    ImuSample s;
    for (int i = 0; i < 3; ++i) {
      s.gyro_dps[i] = s16(g + 2 * i) * kGyroDpsPerLsb;
      s.accel_g[i] = s16(a + 2 * i) * kAccelGPerLsb;
      s.mag_ut[i] = mag[i];
    }
    s.has_gyro = true;
    s.has_mag = opt_.magnetometer;
    out->push_back(s);
  }
  return n;
}

}  // namespace paxsense::agent
