#include "agent/fake_lsm9ds1.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "agent/imu/lsm9ds1.hpp"
#include "common/util/time.hpp"

namespace paxsense::testing {

using namespace agent::lsm9ds1;

namespace {
int odr_of(std::uint8_t ctrl1g) {
  switch (ctrl1g >> 5) {
    case 3: return 119;
    case 4: return 238;
    case 5: return 476;
    case 6: return 952;
    default: return 0;
  }
}
std::int16_t counts(double v, double per_lsb) { return static_cast<std::int16_t>(std::lround(v / per_lsb)); }
}  // namespace

void FakeLsm9ds1::produce() {
  const double now = monotonic_s();
  const int odr = odr_of(ag_[kCtrlReg1G]);
  const bool on = odr > 0 && (ag_[kCtrlReg9] & 0x02) && (ag_[kFifoCtrl] >> 5) == 6;
  if (!on || last_t_ < 0) {
    last_t_ = now;
    return;
  }
  owed_ += (now - last_t_) * odr;
  last_t_ = now;
  while (owed_ >= 1) {
    owed_ -= 1;
    const double t = static_cast<double>(produced_++) / odr;
    Raw r{};
    r.a[0] = counts(0.02, kAccelGPerLsb);
    r.a[1] = counts(-0.03, kAccelGPerLsb);
    r.a[2] = counts(1.0 + 0.01 * std::sin(2 * std::numbers::pi * 10 * t), kAccelGPerLsb);
    r.g[0] = counts(1, kGyroDpsPerLsb);
    r.g[1] = counts(-2, kGyroDpsPerLsb);
    r.g[2] = counts(3, kGyroDpsPerLsb);
    fifo_.push_back(r);
    if (fifo_.size() > 32) {
      fifo_.pop_front();
      overrun_ = true;
      ++overwritten_;
    }
  }
}

void FakeLsm9ds1::write_reg(std::uint8_t addr, std::uint8_t r, std::uint8_t v) {
  if (addr != 0x6A && addr != 0x1C) throw std::runtime_error("I2C write: no device at that address (NACK)");
  produce();
  auto& regs = addr == 0x6A ? ag_ : mag_;
  if (addr == 0x6A && r == kCtrlReg8 && (v & 0x01)) {  // SW_RESET
    ag_.fill(0);
    fifo_.clear();
    overrun_ = false;
    ag_[kCtrlReg8] = 0x04;
    return;
  }
  regs[r] = v;
  if (addr == 0x6A && r == kFifoCtrl && (v >> 5) == 0) fifo_.clear(), overrun_ = false;  // bypass mode empties the FIFO
}

void FakeLsm9ds1::read_regs(std::uint8_t addr, std::uint8_t r, std::uint8_t* out, std::size_t n) {
  if (addr != 0x6A && addr != 0x1C) throw std::runtime_error("I2C read: no device at that address (NACK)");
  produce();
  if (addr == 0x1C) {
    const std::uint8_t base = r & 0x7F;
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint8_t rr = static_cast<std::uint8_t>((r & 0x80) ? base + i : base);
      out[i] = rr == kWhoAmI ? who_am_i_mag : rr >= kOutXLM && rr < kOutXLM + 6 ? static_cast<std::uint8_t>(rr == kOutXLM ? 100 : 0) : mag_[rr];
    }
    return;
  }
  const bool inc = (ag_[kCtrlReg8] & 0x04) != 0;
  if (n > 1 && !inc) throw std::runtime_error("fake LSM9DS1: burst read without IF_ADD_INC");
  if (r == kWhoAmI && n == 1) {
    out[0] = who_am_i_ag;
    return;
  }
  if (r == kFifoSrc && n == 1) {
    out[0] = static_cast<std::uint8_t>(std::min<std::size_t>(fifo_.size(), 32) | (overrun_ ? 0x40 : 0));
    return;
  }
  if ((r == kOutXLG || r == kOutXLXL) && n == 6) {
    Raw s{};
    if (!fifo_.empty()) s = fifo_.front();
    const std::int16_t* v = r == kOutXLG ? s.g : s.a;
    for (int i = 0; i < 3; ++i) {
      out[2 * i] = static_cast<std::uint8_t>(static_cast<std::uint16_t>(v[i]) & 0xFF);
      out[2 * i + 1] = static_cast<std::uint8_t>(static_cast<std::uint16_t>(v[i]) >> 8);
    }
    if (r == kOutXLXL && !fifo_.empty()) {
      fifo_.pop_front();
      overrun_ = false;
    }
    return;
  }
  for (std::size_t i = 0; i < n; ++i) out[i] = ag_[static_cast<std::uint8_t>(r + i)];
}

}  // namespace paxsense::testing
