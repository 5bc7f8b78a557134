// The IIO source against a fake sysfs device directory (files as the kernel's st_lsm6dsx
// driver presents them).
#include "agent/imu/iio_source.hpp"

#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/util/time.hpp"

using namespace paxsense;
using namespace paxsense::agent;
namespace fs = std::filesystem;

namespace {
struct FakeIio {
  fs::path root = fs::temp_directory_path() / ("paxsense-iio-" + std::to_string(::getpid()));
  fs::path dev = root / "iio:device3";
  FakeIio() {
    fs::create_directories(dev);
    put("name", "lsm9ds1");
    // 0.000598 m/s² per count (±2 g): z = 16400 counts ≈ 1.0000 g; gyro 0.000153 rad/s per count.
    put("in_accel_x_raw", "164");
    put("in_accel_y_raw", "-328");
    put("in_accel_z_raw", "16400");
    put("in_accel_scale", "0.000598");
    put("in_anglvel_x_raw", "114");
    put("in_anglvel_y_raw", "0");
    put("in_anglvel_z_raw", "-114");
    put("in_anglvel_scale", "0.000153");
    put("sampling_frequency", "59.5");
    put("sampling_frequency_available", "59.5 119 238 476 952");
  }
  ~FakeIio() { fs::remove_all(root); }
  void put(const std::string& f, const std::string& v) { std::ofstream(dev / f) << v << "\n"; }
  std::string get(const std::string& f) {
    std::ifstream i(dev / f);
    std::string s;
    std::getline(i, s);
    return s;
  }
};
AgentConfig cfg_for(const std::string& device, double rate) {
  AgentConfig c;
  c.source.type = "iio";
  c.source.iio_device = device;
  c.source.rate_hz = rate;
  return c;
}
}  // namespace

TEST_CASE("IIO source: found by name, scaled to g and deg/s, paced at its rate on a steady clock", "[agent][iio]") {
  FakeIio f;
  IioSource src(cfg_for("lsm9ds1", 100), f.root.string());
  CHECK(src.directory() == f.dev.string());
  CHECK(f.get("sampling_frequency") == "119");  // the smallest available rate ≥ 100 Hz
  ImuSample s, first;
  REQUIRE(src.read(&first));
  const double t0 = monotonic_s();
  const auto d0 = src.dropped_samples();
  for (int k = 1; k < 50; ++k) REQUIRE(src.read(&s));
  // Times stay on the count grid; a poll missed on a loaded (or emulated) machine is counted
  // as a drop and its slot skipped, never squeezed in.
  const auto lost = src.dropped_samples() - d0;
  CHECK(lost <= 10);
  CHECK(s.time_s - first.time_s == Approx(static_cast<double>(49 + lost) * 0.01).margin(1e-9));
  CHECK(monotonic_s() - t0 == Approx(static_cast<double>(49 + lost) * 0.01).margin(0.15));
  CHECK(s.accel_g[2] == Approx(16400 * 0.000598 / kStandardGravity));
  CHECK(s.accel_g[2] == Approx(1.0).margin(0.001));
  CHECK(s.accel_g[1] == Approx(-328 * 0.000598 / kStandardGravity));
  CHECK(s.has_gyro);
  CHECK(s.gyro_dps[0] == Approx(114 * 0.000153 * 180 / M_PI));
  // Values change as the driver updates them.
  f.put("in_accel_z_raw", "8200");
  REQUIRE(src.read(&s));
  CHECK(s.accel_g[2] == Approx(0.5).margin(0.001));
  // A stall shows up as dropped samples and the timeline stays on the clock.
  usleep(300000);
  REQUIRE(src.read(&s));
  CHECK(src.dropped_samples() >= 25);
  CHECK(s.time_s == Approx(monotonic_s()).margin(0.05));
}

TEST_CASE("IIO source: a missing device or file is a clear error", "[agent][iio]") {
  FakeIio f;
  CHECK_THROWS_WITH(IioSource(cfg_for("lsm6dsl", 100), f.root.string()), Catch::Contains("no IIO device 'lsm6dsl'"));
  fs::remove(f.dev / "in_accel_y_raw");
  CHECK_THROWS_WITH(IioSource(cfg_for(f.dev.string(), 100), f.root.string()), Catch::Contains("in_accel_y_raw"));
  f.put("in_accel_y_raw", "0");
  f.put("in_accel_scale", "zero");
  CHECK_THROWS_WITH(IioSource(cfg_for(f.dev.string(), 100), f.root.string()), Catch::Contains("unusable scale"));
  // Config: the key is read and checked.
  const auto j = nlohmann::json::parse(R"({"server_url":"https://127.0.0.1:1","token":"t","car_id":"c","device_id":"d","spool_dir":"/tmp/x",
                                           "source":{"type":"iio","device":"lsm9ds1","rate_hz":200}})");
  CHECK(agent_config_from_json(j).source.rate_hz == 200);
}
