// Devices' health against a real server: a heartbeat (POST /api/v1/heartbeat) records a device's
// health without summaries; /metrics counts devices never seen, silent (not heard from within
// --device-silent-after), with a sensor fault, and their spools' pending and dropped summaries;
// the car and device views say "silent" and "sensor_fault".
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <sstream>
#include <thread>

#include "common/summary/codec.hpp"
#include "support/flat_summary.hpp"
#include "integration/server_fixture.hpp"

using namespace paxsense;
using namespace paxsense::testing;
using nlohmann::json;

namespace {
json car_device(net::HttpClient& c, const std::map<std::string, std::string>& auth, const std::string& car) {
  const json v = json::parse(c.get("/api/v1/cars/" + car, auth).body);
  return v["device"];
}
}  // namespace

TEST_CASE("heartbeats keep a quiet car from counting as silent; /metrics counts devices' health", "[integration][api][health]") {
  ServerFixture srv("health", {"--device-silent-after", "3"});
  auto c = srv.client();
  const std::map<std::string, std::string> admin{{"Authorization", "Bearer " + srv.admin_key()}};
  const auto [dev, tok] = srv.provision("car-h");
  const auto [dev2, tok2] = srv.provision("car-i");
  auto metrics = [&] { return c->get("/metrics").body; };
  std::string m = metrics();
  CHECK(metric_value(m, "paxsense_devices_never_seen") == 2);
  CHECK(metric_value(m, "paxsense_devices_silent") == 0);

  // Only a device token may send one.
  CHECK(c->request("POST", "/api/v1/heartbeat", "", "", {}).status == 401);
  CHECK(c->request("POST", "/api/v1/heartbeat", "", "", admin).status == 403);

  // A device whose sensor has failed: nothing to upload, but its health arrives.
  const std::map<std::string, std::string> hb{{"Authorization", "Bearer " + tok},
                                              {"X-Paxsense-Agent-Version", "9.9.9"},
                                              {"X-Paxsense-Sensor", "failed: i2c read: Remote I/O error"},
                                              {"X-Paxsense-Spool-Depth", "7"},
                                              {"X-Paxsense-Drops", "2"},
                                              {"X-Paxsense-Cpu-Temp-C", "61.5"}};
  auto r = c->request("POST", "/api/v1/heartbeat", "", "application/octet-stream", hb);
  REQUIRE(r.status == 200);
  CHECK(json::parse(r.body)["device_id"] == dev);
  // The other car's agent is healthy.
  REQUIRE(c->request("POST", "/api/v1/heartbeat", "", "", {{"Authorization", "Bearer " + tok2}, {"X-Paxsense-Sensor", "ok"}}).status == 200);
  m = metrics();  // (well within the 3 s)
  CHECK(metric_value(m, "paxsense_devices_never_seen") == 0);
  CHECK(metric_value(m, "paxsense_devices_silent") == 0);
  CHECK(metric_value(m, "paxsense_devices_sensor_fault") == 1);
  CHECK(metric_value(m, "paxsense_devices_spooled_summaries") == 7);
  CHECK(metric_value(m, "paxsense_devices_dropped_summaries") == 2);
  CHECK(metric_value(m, "paxsense_summaries_stored") == 0);  // a heartbeat stores no summary
  json d = car_device(*c, admin, "car-h");
  CHECK(d["sensor_status"] == "failed: i2c read: Remote I/O error");
  CHECK(d["sensor_fault"] == true);
  CHECK(d["silent"] == false);
  CHECK(d["agent_version"] == "9.9.9");
  CHECK(d["spool_depth"] == 7);
  CHECK(d["cpu_temp_c"] == 61.5);
  CHECK(!d["last_seen"].is_null());
  CHECK(car_device(*c, admin, "car-i")["sensor_fault"] == false);

  // Nothing from either for longer than --device-silent-after: both silent (a silent device's
  // sensor is not counted as a fault, nor its spool: what it said last is old).
  std::this_thread::sleep_for(std::chrono::milliseconds(3600));
  m = metrics();
  CHECK(metric_value(m, "paxsense_devices_silent") == 2);
  CHECK(metric_value(m, "paxsense_devices_sensor_fault") == 0);
  CHECK(metric_value(m, "paxsense_devices_spooled_summaries") == 0);
  CHECK(car_device(*c, admin, "car-h")["silent"] == true);
  const json devices = json::parse(c->get("/api/v1/devices", admin).body)["devices"];
  REQUIRE(devices.size() == 2);
  for (const auto& x : devices) CHECK(x["silent"] == true);

  // An upload counts as contact too; its health replaces the fault.
  r = c->request("POST", "/api/v1/summaries", flat_summary_wire(dev, "car-h", 1, 2e-4), kSummaryContentType,
                 {{"Authorization", "Bearer " + tok}, {"X-Paxsense-Sensor", "ok"}, {"X-Paxsense-Spool-Depth", "0"}});
  REQUIRE(r.status == 200);
  m = metrics();
  CHECK(metric_value(m, "paxsense_devices_silent") == 1);
  CHECK(metric_value(m, "paxsense_devices_sensor_fault") == 0);
  d = car_device(*c, admin, "car-h");
  CHECK(d["silent"] == false);
  CHECK(d["sensor_fault"] == false);
  // A revoked device is none of these.
  REQUIRE(c->request("DELETE", "/api/v1/devices/" + dev2, "", "", admin).status == 200);
  CHECK(metric_value(metrics(), "paxsense_devices_silent") == 0);
  // The access log names the device on its heartbeats.
  int named = 0;
  std::istringstream log(srv.process().log());
  for (std::string line; std::getline(log, line);)
    if (line.find("path=/api/v1/heartbeat route=/api/v1/heartbeat status=200 ") != std::string::npos && line.ends_with(" who=" + dev)) ++named;
  CHECK(named == 1);
}
