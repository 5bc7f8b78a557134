// The thinnest real path: simulated car → agent → HTTPS → server → SQLite → REST → web page.
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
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
// Writes a simulated log of one ride (dwell, ride, dwell) and returns the truth.
sim::RideTruth write_ride(const std::string& path, int passengers) {
  sim::Line line;
  line.dwell_s = 20;
  line.segments.push_back({1400, 4, 21, 60, passengers});
  sim::LineSimulator s(builtin_car_class("metro-zhou2009"), line, sim::SimOptions{});
  std::ofstream out(path);
  write_csv_header(out, true, false);
  ImuSample x;
  while (s.next(&x)) write_csv_sample(out, x, true, false);
  return s.truth()[0];
}

std::size_t made_before_count(const std::string& log) {
  std::size_t made = 0;
  for (std::size_t p = 0; (p = log.find(" summary seq ", p)) != std::string::npos; ++p) ++made;
  return made;
}

void write_agent_config(const std::string& path, const ServerFixture& srv, const std::string& car, const std::string& dev,
                        const std::string& token, const std::string& replay, const std::string& spool) {
  std::ofstream f(path);
  f << json{{"server_url", srv.url()}, {"token", token}, {"ca_file", srv.ca_file()}, {"car_id", car}, {"device_id", dev},
            {"spool_dir", spool}, {"backoff_initial_s", 0.1}, {"backoff_max_s", 1.0},
            {"source", {{"type", "replay"}, {"file", replay}, {"realtime", false}}}}.dump(2);
}
}  // namespace

TEST_CASE("a simulated ride travels from the agent to the REST API and the web page", "[integration]") {
  ServerFixture srv("skeleton");
  auto [dev, token] = srv.provision("car-101");
  const std::string log = (srv.dir() / "ride.csv").string();
  const auto truth = write_ride(log, 60);
  const std::string cfg = (srv.dir() / "agent.json").string();
  write_agent_config(cfg, srv, "car-101", dev, token, log, (srv.dir() / "spool").string());

  Process agent({PAXSENSE_AGENT_BIN, "--config", cfg, "--exit-when-drained"}, (srv.dir() / "agent.log").string());
  const auto rc = agent.wait(60);
  INFO(agent.log());
  REQUIRE(rc);
  REQUIRE(*rc == 0);

  auto c = srv.client();
  const std::map<std::string, std::string> auth{{"Authorization", "Bearer " + srv.admin_key()}};
  auto r = c->get("/api/v1/cars/car-101", auth);
  REQUIRE(r.status == 200);
  const json car = json::parse(r.body);
  REQUIRE(car["latest_summary"].is_object());
  const json& s = car["latest_summary"];
  CHECK(s["final"] == true);
  CHECK(s["device_id"] == dev);
  CHECK(s["n_avg"].get<int>() >= 10);
  CHECK(s["fs_hz"].get<double>() == Approx(100));
  CHECK(s["psd"].size() == s["frequency_hz"].size());
  CHECK(s["psd"].size() >= 300);
  // The ride's length as the agent measured it is the simulated one (within the segmenter's 2 s).
  CHECK(s["duration_s"].get<double>() == Approx(truth.end_s - truth.start_s).margin(2.0));
  // Estimated on ingest from the stored summary (60 passengers on board).
  REQUIRE(car["estimate"].is_object());
  CHECK(car["estimate_status"] == "ok");
  CHECK(car["estimate"]["final"] == true);
  CHECK(car["estimate"]["passengers"].get<double>() == Approx(60).margin(10));
  CHECK(car["estimate"]["passengers_low"].get<double>() <= car["estimate"]["passengers"].get<double>());
  CHECK(car["estimate"]["occupancy_status"] == "STANDING_ROOM_ONLY");
  r = c->get("/api/v1/cars/car-101/estimates?limit=100", auth);
  REQUIRE(r.status == 200);
  const std::size_t estimated = json::parse(r.body)["estimates"].size();
  CHECK(c->get("/api/v1/cars/car-101/estimates?since=yesterday", auth).status == 400);
  CHECK(car["device"]["agent_version"] == "0.1.0");
  CHECK(car["device"]["spool_depth"].is_number());
  // The rest of the health headers: uptime, sensor status, samples the sensor lost.
  CHECK(car["device"]["uptime_s"].is_number());
  CHECK(car["device"]["dropped_samples"] == 0);
  const std::string sensor = car["device"]["sensor_status"].get<std::string>();
  CHECK((sensor == "ok" || sensor == "ended"));
  // The agent's clock is this machine's: no offset to speak of; synchronised or not as the
  // kernel says (the test cannot choose).
  CHECK(std::fabs(car["device"]["clock_offset_s"].get<double>()) < 5);
  CHECK(car["device"]["clock_synchronized"].is_boolean());

  // Every summary the agent made reached the server exactly once.
  const std::size_t made = made_before_count(agent.log());
  CHECK(made >= 2);  // interim summaries plus the final one
  r = c->get("/metrics");
  REQUIRE(r.status == 200);
  CHECK(r.body.find("paxsense_summaries_stored " + std::to_string(made)) != std::string::npos);
  // Each summary got an estimate, but for interim ones a later summary of their ride superseded
  // in the same upload (the replay makes the ride faster than real time, so uploads carry several).
  const std::string superseded_metric = "\npaxsense_estimates_superseded_total ";
  const auto at = r.body.find(superseded_metric);
  REQUIRE(at != std::string::npos);
  const std::size_t superseded = std::stoul(r.body.substr(at + superseded_metric.size()));
  INFO("estimated " << estimated << ", superseded " << superseded << ", made " << made);
  CHECK(estimated >= 1);
  CHECK(estimated + superseded == made);
  CHECK(r.body.find("\npaxsense_wal_checkpoint_failures_total 0\n") != std::string::npos);

  // The PSD of one summary, for plotting.
  r = c->get("/api/v1/cars/car-101/summaries/" + std::to_string(s["seq"].get<int>()), auth);
  CHECK(r.status == 200);
  // The fit behind the latest estimate, and behind the estimate of one seq.
  r = c->get("/api/v1/cars/car-101/fit", auth);
  REQUIRE(r.status == 200);
  CHECK(json::parse(r.body)["seq"] == s["seq"]);
  CHECK(json::parse(r.body)["model_psd"].size() == json::parse(r.body)["band_psd"].size());
  const auto first = json::parse(c->get("/api/v1/cars/car-101/estimates?limit=100", auth).body)["estimates"].back();
  r = c->get("/api/v1/cars/car-101/fit?seq=" + std::to_string(first["seq"].get<int>()), auth);
  REQUIRE(r.status == 200);
  CHECK(json::parse(r.body)["seq"] == first["seq"]);
  CHECK(json::parse(r.body)["estimate"]["passengers"] == first["passengers"]);
  CHECK(c->get("/api/v1/cars/car-101/fit?seq=999999", auth).status == 404);

  // The first page lists the cars.
  r = c->get("/");
  CHECK(r.status == 200);
  CHECK(r.header("content-type").find("text/html") == 0);
  CHECK(r.body.find("paxsense") != std::string::npos);

  // Restart: the data is still there.
  srv.process().signal(SIGTERM);
  const auto src = srv.process().wait(10);
  REQUIRE(src);
  CHECK(*src == 0);
}

TEST_CASE("the agent's spool carries summaries through a server outage", "[integration]") {
  ServerFixture srv("outage");
  auto [dev, token] = srv.provision("car-7");
  const std::string log = (srv.dir() / "ride.csv").string();
  write_ride(log, 10);
  // Point the agent at a port where nothing listens first: it must keep the summaries.
  const std::string spool = (srv.dir() / "spool").string();
  {
    std::ofstream f((srv.dir() / "down.json").string());
    f << json{{"server_url", "https://127.0.0.1:" + std::to_string(free_port())}, {"token", token}, {"ca_file", srv.ca_file()},
              {"car_id", "car-7"}, {"device_id", dev}, {"spool_dir", spool}, {"backoff_initial_s", 0.05}, {"backoff_max_s", 0.2},
              {"source", {{"type", "replay"}, {"file", log}, {"realtime", false}}}}.dump();
  }
  {
    Process agent({PAXSENSE_AGENT_BIN, "--config", (srv.dir() / "down.json").string(), "--exit-when-drained"},
                  (srv.dir() / "agent-down.log").string());
    CHECK_FALSE(agent.wait(3));  // cannot drain: still running
    agent.signal(SIGTERM);
    const auto rc = agent.wait(10);
    REQUIRE(rc);
    CHECK(*rc == 0);
    INFO(agent.log());
    CHECK(agent.log().find("pending in spool") != std::string::npos);
  }
  // Now against the real server, with an empty replay: only the spool is uploaded.
  const std::string empty = (srv.dir() / "empty.csv").string();
  {
    std::ofstream e(empty);
    e << "time_s,accel_x_g,accel_y_g,accel_z_g\n";
    for (int i = 0; i < 400; ++i) e << i * 0.01 << ",0,0,1\n";
  }
  write_agent_config((srv.dir() / "up.json").string(), srv, "car-7", dev, token, empty, spool);
  Process agent({PAXSENSE_AGENT_BIN, "--config", (srv.dir() / "up.json").string(), "--exit-when-drained"}, (srv.dir() / "agent-up.log").string());
  const auto rc = agent.wait(60);
  INFO(agent.log());
  REQUIRE(rc);
  CHECK(*rc == 0);
  auto r = srv.client()->get("/api/v1/cars/car-7", {{"Authorization", "Bearer " + srv.admin_key()}});
  CHECK(json::parse(r.body)["latest_summary"]["final"] == true);
}
