// The LSM9DS1 driver and live source against a register-level fake device.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <thread>

#include "agent/config.hpp"
#include "agent/fake_lsm9ds1.hpp"
#include "agent/imu/lsm9ds1.hpp"
#include "agent/imu/lsm9ds1_source.hpp"
#include "common/util/time.hpp"

using namespace paxsense;
using namespace paxsense::agent;
using paxsense::testing::FakeLsm9ds1;

TEST_CASE("LSM9DS1: identity checked, registers configured as documented", "[agent][lsm9ds1]") {
  FakeLsm9ds1 bus;
  Lsm9ds1Options o;
  Lsm9ds1 dev(bus, o);
  dev.init();
  CHECK(bus.reg(0x6A, lsm9ds1::kCtrlReg1G) == 0x60);   // ODR 119 Hz, ±245 dps
  CHECK(bus.reg(0x6A, lsm9ds1::kCtrlReg6XL) == 0x67);  // ODR 119 Hz, ±2 g, BW_SCAL_ODR, 50 Hz anti-alias
  CHECK(bus.reg(0x6A, lsm9ds1::kCtrlReg8) == 0x44);    // BDU, IF_ADD_INC
  CHECK(bus.reg(0x6A, lsm9ds1::kCtrlReg9) == 0x02);    // FIFO_EN
  CHECK(bus.reg(0x6A, lsm9ds1::kFifoCtrl) == 0xC0);    // continuous mode
  CHECK(bus.reg(0x1C, lsm9ds1::kCtrlReg3M) == 0x00);   // magnetometer continuous

  FakeLsm9ds1 wrong;
  wrong.who_am_i_ag = 0x69;
  Lsm9ds1 d2(wrong, o);
  CHECK_THROWS_WITH(d2.init(), Catch::Contains("WHO_AM_I 0x69") && Catch::Contains("0x6a"));
  FakeLsm9ds1 no_mag;
  no_mag.who_am_i_mag = 0x00;
  Lsm9ds1 d3(no_mag, o);
  CHECK_THROWS_WITH(d3.init(), Catch::Contains("magnetometer at 0x1c"));
  o.odr_hz = 100;
  CHECK_THROWS_WITH(Lsm9ds1(bus, o), Catch::Contains("ODR 100 Hz unsupported"));
}

TEST_CASE("LSM9DS1 source: every sample, in order, in physical units, on a steady clock", "[agent][lsm9ds1]") {
  Lsm9ds1Options o;
  o.odr_hz = 238;  // a 134 ms FIFO: slack for a loaded test machine
  auto fake = std::make_unique<FakeLsm9ds1>();
  FakeLsm9ds1* f = fake.get();
  Lsm9ds1Source src(std::move(fake), o);
  CHECK(src.fs_hz() == 238);
  const double wall0 = monotonic_s();
  ImuSample s, prev;
  double max_dev = 0;
  for (int k = 0; k < 600; ++k) {
    REQUIRE(src.read(&s));
    if (k > 0) CHECK(s.time_s - prev.time_s == Approx(1.0 / 238).margin(1e-9));
    // Sample k of the fake: z = 1 g + 0.01 g·sin(2π·10·k/952), to the 0.061 mg step.
    max_dev = std::max(max_dev, std::fabs(s.accel_g[2] - (1.0 + 0.01 * std::sin(2 * M_PI * 10 * k / 238.0))));
    prev = s;
  }
  CHECK(max_dev < 0.0001);
  CHECK(s.accel_g[0] == Approx(0.02).margin(1e-4));
  CHECK(s.accel_g[1] == Approx(-0.03).margin(1e-4));
  CHECK(s.gyro_dps[1] == Approx(-2).margin(0.01));
  CHECK(s.has_gyro);
  CHECK(src.dropped_samples() == 0);
  CHECK(f->overwritten() == 0);
  // The timeline follows the clock, and UTC follows it at the start offset.
  CHECK(s.time_s == Approx(monotonic_s()).margin(0.1));
  CHECK(static_cast<double>(src.utc_ms(s.time_s)) == Approx(static_cast<double>(utc_now_ms())).margin(150));
  CHECK(monotonic_s() - wall0 == Approx(600 / 238.0).margin(0.3));
}

TEST_CASE("LSM9DS1 source: a FIFO overrun is detected, counted, and the timeline kept on the clock", "[agent][lsm9ds1]") {
  Lsm9ds1Options o;
  o.odr_hz = 952;
  auto fake = std::make_unique<FakeLsm9ds1>();
  FakeLsm9ds1* f = fake.get();
  Lsm9ds1Source src(std::move(fake), o);
  ImuSample s;
  for (int k = 0; k < 200; ++k) REQUIRE(src.read(&s));
  const double before = s.time_s;
  // Drain what is buffered, then stall for 0.3 s: the 32-sample FIFO (34 ms) overflows.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  for (int k = 0; k < 400; ++k) REQUIRE(src.read(&s));
  CHECK(src.overruns() >= 1);
  const double lost = static_cast<double>(f->overwritten());
  CHECK(lost > 150);
  CHECK(static_cast<double>(src.dropped_samples()) == Approx(lost).epsilon(0.15));
  CHECK(s.time_s - before == Approx(0.3 + 400 / 952.0).margin(0.1));
  CHECK(s.time_s == Approx(monotonic_s()).margin(0.1));
}

TEST_CASE("LSM9DS1 config: choices validated with the key named", "[agent][lsm9ds1][config]") {
  const std::string base = R"({"server_url":"https://127.0.0.1:1","token":"t","car_id":"c","device_id":"d","spool_dir":"/tmp/x","source":)";
  auto cfg = agent_config_from_json(nlohmann::json::parse(base + R"({"type":"lsm9ds1","bus":"/dev/i2c-7","odr_hz":238}})"));
  CHECK(cfg.source.bus == "/dev/i2c-7");
  CHECK(cfg.source.odr_hz == 238);
  CHECK_THROWS_WITH(agent_config_from_json(nlohmann::json::parse(base + R"({"type":"lsm9ds1","odr_hz":200}})")), Catch::Contains("source.odr_hz"));
  CHECK_THROWS_WITH(agent_config_from_json(nlohmann::json::parse(base + R"({"type":"lsm9ds1","accel_bw_hz":60}})")), Catch::Contains("source.accel_bw_hz"));
  // No such bus here: a clear error when the source is opened.
  auto bad = agent_config_from_json(nlohmann::json::parse(base + R"({"type":"lsm9ds1","bus":"/dev/i2c-nonexistent"}})"));
  CHECK_THROWS_WITH(make_source(bad), Catch::Contains("cannot open I2C bus /dev/i2c-nonexistent"));
}
