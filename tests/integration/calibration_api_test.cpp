// Calibration through the API: labelled rides already on the server → POST calibration → the
// car's later estimates use it.
#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <fstream>
#include <optional>
#include <thread>
#include <nlohmann/json.hpp>

#include "common/io/csv_log.hpp"
#include "common/sim/line_simulator.hpp"
#include "common/vehicle/car_class.hpp"
#include "integration/server_fixture.hpp"
#include "test_paths.hpp"

using namespace paxsense;
using namespace paxsense::testing;
using nlohmann::json;

namespace {
CarClass real_car() {  // 1.5 t heavier and 4 % softer than its class
  CarClass c = builtin_car_class("metro-zhou2009");
  c.carbody_pitch_inertia_kgm2 *= (c.carbody_mass_kg + 1500) / c.carbody_mass_kg;
  c.carbody_mass_kg += 1500;
  c.bending_stiffness_Nm2 *= 0.96;
  return c;
}

void write_line(const std::string& path, const std::vector<int>& loads, std::uint64_t seed) {
  sim::Line line;
  line.dwell_s = 25;
  for (std::size_t i = 0; i < loads.size(); ++i) line.segments.push_back({1600, 4, seed + i, 50.0 + 10.0 * static_cast<double>(i), loads[i]});
  sim::SimOptions o;
  o.seed = seed;
  sim::LineSimulator s(real_car(), line, o);
  std::ofstream out(path);
  write_csv_header(out, true, false);
  ImuSample x;
  while (s.next(&x)) write_csv_sample(out, x, true, false);
}

int run_agent(const ServerFixture& srv, const std::string& dev, const std::string& token, const std::string& log, const std::string& tag) {
  const std::string cfg = (srv.dir() / (tag + ".json")).string();
  {
    std::ofstream f(cfg);
    f << json{{"server_url", srv.url()}, {"token", token}, {"ca_file", srv.ca_file()}, {"car_id", "car-9"}, {"device_id", dev},
              {"spool_dir", (srv.dir() / "spool").string()}, {"interim_s", 0},
              {"source", {{"type", "replay"}, {"file", log}, {"realtime", false}}}}.dump();
  }
  Process agent({PAXSENSE_AGENT_BIN, "--config", cfg, "--exit-when-drained"}, (srv.dir() / (tag + ".log")).string());
  const auto rc = agent.wait(90);
  INFO(agent.log());
  REQUIRE(rc);
  return *rc;
}
}  // namespace

TEST_CASE("a car calibrated through the API is estimated with its calibration", "[integration][calibration]") {
  ServerFixture srv("calib");
  auto [dev, token] = srv.provision("car-9");
  const std::map<std::string, std::string> admin{{"Authorization", "Bearer " + srv.admin_key()}};
  write_line((srv.dir() / "labelled.csv").string(), {0, 80, 170}, 40);
  REQUIRE(run_agent(srv, dev, token, (srv.dir() / "labelled.csv").string(), "a1") == 0);
  auto c = srv.client();
  auto r = c->get("/api/v1/cars/car-9/estimates", admin);
  REQUIRE(r.status == 200);
  auto est = json::parse(r.body)["estimates"];
  REQUIRE(est.size() == 3);  // newest first, final summaries only (interim_s 0)
  const int loads[] = {170, 80, 0};
  json rides = json::array();
  for (int i = 0; i < 3; ++i) rides.push_back({{"seq", est[i]["seq"]}, {"passengers", loads[i]}});
  // Uncalibrated, this car reads heavy.
  CHECK(est[1]["passengers"].get<double>() > 95);

  CHECK(c->request("POST", "/api/v1/cars/car-9/calibration", json{{"rides", json::array({rides[0]})}}.dump(), "application/json", admin).status == 400);
  CHECK(c->request("POST", "/api/v1/cars/car-9/calibration", R"({"rides":[{"seq":999,"passengers":1},{"seq":998,"passengers":2}]})",
                   "application/json", admin).status == 400);
  CHECK(c->request("POST", "/api/v1/cars/car-9/calibration", json{{"rides", rides}}.dump(), "application/json").status == 401);
  // The fit runs on its own connection; a second calibration sent while it runs is refused
  // (one at a time), seen through /metrics' paxsense_calibrations_running.
  std::atomic<bool> first_answered{false};
  net::HttpResponse first;
  std::thread fitting([&] {
    auto c2 = srv.client();
    first = c2->request("POST", "/api/v1/cars/car-9/calibration", json{{"rides", rides}}.dump(), "application/json", admin);
    first_answered = true;
  });
  bool seen_running = false;
  for (int i = 0; i < 3000 && !seen_running && !first_answered; ++i) {  // up to 60 s
    seen_running = c->get("/metrics").body.find("paxsense_calibrations_running 1\n") != std::string::npos;
    if (!seen_running) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::optional<net::HttpResponse> second;
  bool first_done_before = false;
  if (seen_running) {
    first_done_before = first_answered;
    second = c->request("POST", "/api/v1/cars/car-9/calibration", json{{"rides", rides}}.dump(), "application/json", admin);
  }
  fitting.join();
  r = first;
  INFO(r.body);
  REQUIRE(r.status == 200);
  CHECK(seen_running);  // the fit takes seconds; the metric shows it
  // (The metric is polled every 20 ms and a fit of these three rides takes over a second, so the
  // second request arrives while the first fit runs.)
  if (second && !first_done_before) {
    INFO("second calibration: " << second->status << " " << second->body);
    CHECK(second->status == 429);
    if (second->status == 429) {
      CHECK(json::parse(second->body)["error"]["code"] == "calibration_busy");
      CHECK(!second->header("retry-after").empty());
    }
  }
  CHECK(c->get("/metrics").body.find("paxsense_calibrations_running 0\n") != std::string::npos);
  r = c->get("/api/v1/cars/car-9", admin);
  CHECK(json::parse(r.body)["calibration"]["rides"] == 3);

  // A new ride with 120 passengers, estimated with the calibration.
  write_line((srv.dir() / "new.csv").string(), {120}, 77);
  REQUIRE(run_agent(srv, dev, token, (srv.dir() / "new.csv").string(), "a2") == 0);
  r = c->get("/api/v1/cars/car-9", admin);
  const json car = json::parse(r.body);
  INFO(car.dump());
  CHECK(car["estimate"]["passengers"].get<double>() == Approx(120).margin(8));
  // The model explains the ride (a real agent's summary, the sensor where it says).
  CHECK(car["estimate"]["deviance_per_bin"].get<double>() > 0.3);
  CHECK(car["estimate"]["deviance_per_bin"].get<double>() < 3);
  CHECK(car["estimate"]["poor_fit"] == false);
  // Estimated on the class's table, which the uncalibrated estimates built: one table in all.
  const std::string m = c->get("/metrics").body;
  INFO(m);
  CHECK(m.find("paxsense_estimator_table_builds_total 1\n") != std::string::npos);
  CHECK(m.find("paxsense_estimator_tables 1\n") != std::string::npos);
  CHECK(m.find("paxsense_estimator_table_evictions_total 0\n") != std::string::npos);
}

TEST_CASE("a calibration file is installed through the API after checks against the car's class", "[integration][calibration]") {
  ServerFixture srv("calib-put");
  srv.provision("car-3");
  const std::map<std::string, std::string> admin{{"Authorization", "Bearer " + srv.admin_key()}};
  auto c = srv.client();
  // As `paxsense calibrate --out` writes it (the car's class is metro-zhou2009).
  json cal{{"car_class", "metro-zhou2009"}, {"carbody_mass_offset_kg", 900.0}, {"bending_stiffness_scale", 0.97}, {"noise_ug_per_rthz", 150},
           {"rides", 6}, {"carbody_mass_offset_sd_kg", 300.0}, {"bending_stiffness_log_sd", 0.008}, {"mass_stiffness_correlation", 0.99}};
  auto put = [&](const json& body, const std::map<std::string, std::string>& h, const std::string& car = "car-3") {
    return c->request("PUT", "/api/v1/cars/" + car + "/calibration", body.dump(), "application/json", h);
  };
  CHECK(put(cal, {}).status == 401);
  CHECK(put(cal, admin, "car-404").status == 404);
  json bad = cal;
  bad.erase("bending_stiffness_scale");
  CHECK(put(bad, admin).status == 400);
  bad = cal;
  bad["carbody_mass_offset_sd_kg"] = -1;
  CHECK(put(bad, admin).status == 400);
  bad = cal;
  bad["car_class"] = "metro-zhou2009-air";
  auto r = put(bad, admin);
  CHECK(r.status == 422);
  CHECK(r.body.find("not 'metro-zhou2009'") != std::string::npos);
  bad = cal;
  bad["bending_stiffness_scale"] = 2.5;
  CHECK(put(bad, admin).status == 422);
  // Nothing was stored by the refusals.
  r = c->get("/api/v1/cars/car-3", admin);
  CHECK(json::parse(r.body)["calibration"].is_null());

  // Valid, but beyond the class table's loads: installed, and the answer says it costs a table.
  bad = cal;
  bad["carbody_mass_offset_kg"] = 6000.0;
  r = put(bad, admin);
  REQUIRE(r.status == 200);
  CHECK(json::parse(r.body)["class_table"] == false);

  r = put(cal, admin);
  INFO(r.body);
  REQUIRE(r.status == 200);
  CHECK(json::parse(r.body)["class_table"] == true);
  r = c->get("/api/v1/cars/car-3", admin);
  const json got = json::parse(r.body)["calibration"];
  CHECK(got["carbody_mass_offset_kg"] == 900.0);
  CHECK(got["bending_stiffness_scale"] == 0.97);
  CHECK(got["carbody_mass_offset_sd_kg"] == 300.0);

  // The calibration holds for its class: a change of class is refused while it is in place
  // (the car's estimates would all have failed), and allowed once it is removed.
  auto patch = [&](const json& body) { return c->request("PATCH", "/api/v1/cars/car-3", body.dump(), "application/json", admin); };
  r = patch({{"car_class", "metro-zhou2009-air"}});
  CHECK(r.status == 409);
  CHECK(r.body.find("calibrated for class 'metro-zhou2009'") != std::string::npos);
  CHECK(patch({{"car_class", "metro-zhou2009"}}).status == 200);  // the same class: nothing changes
  CHECK(patch({{"label", "renamed"}}).status == 200);
  r = c->get("/api/v1/cars/car-3", admin);
  CHECK(json::parse(r.body)["car_class"] == "metro-zhou2009");
  CHECK(json::parse(r.body)["calibration"]["carbody_mass_offset_kg"] == 900.0);

  auto del = [&](const std::map<std::string, std::string>& h, const std::string& car = "car-3") {
    return c->request("DELETE", "/api/v1/cars/" + car + "/calibration", "", "", h);
  };
  CHECK(del({}).status == 401);
  CHECK(del(admin, "car-404").status == 404);
  r = del(admin);
  REQUIRE(r.status == 200);
  CHECK(json::parse(r.body)["removed"] == true);
  CHECK(json::parse(del(admin).body)["removed"] == false);  // idempotent
  r = c->get("/api/v1/cars/car-3", admin);
  CHECK(json::parse(r.body)["calibration"].is_null());
  r = patch({{"car_class", "metro-zhou2009-air"}});
  INFO(r.body);
  CHECK(r.status == 200);
  CHECK(json::parse(r.body)["car_class"] == "metro-zhou2009-air");
  // The old class's calibration is now refused as any other class's is.
  CHECK(put(cal, admin).status == 422);
}
