// A device's token replaced while the device keeps its id (POST /api/v1/devices/{id}/token): the
// old token's grace, its end, the new expiry; and an agent whose token file gets the new token
// uploads the summaries it spooled under the old one, all of them, under the same device id.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <thread>

#include "common/io/csv_log.hpp"
#include "common/sim/line_simulator.hpp"
#include "common/summary/codec.hpp"
#include "common/util/time.hpp"
#include "common/vehicle/car_class.hpp"
#include "support/flat_summary.hpp"
#include "integration/server_fixture.hpp"
#include "test_paths.hpp"

using namespace paxsense;
using namespace paxsense::testing;
using nlohmann::json;

namespace {
std::string code(const net::HttpResponse& r) { return json::parse(r.body)["error"]["code"]; }

// Writes the token as an operator would: a new file renamed over the old one.
void write_token(const std::filesystem::path& file, const std::string& token) {
  const auto tmp = file.string() + ".new";
  std::ofstream(tmp) << token << "\n";
  std::filesystem::rename(tmp, file);
}
}  // namespace

TEST_CASE("a device's new token: the old one's grace, then only the new one", "[integration][api][token]") {
  ServerFixture srv("rotate");
  auto c = srv.client();
  const std::map<std::string, std::string> admin{{"Authorization", "Bearer " + srv.admin_key()}};
  const auto [dev, old_token] = srv.provision("car-r");
  auto upload = [&](const std::string& token, std::uint64_t seq) {
    return c->request("POST", "/api/v1/summaries", flat_summary_wire(dev, "car-r", seq, 2e-4), kSummaryContentType,
                      {{"Authorization", "Bearer " + token}});
  };
  REQUIRE(upload(old_token, 1).status == 200);

  // Only an admin; only an active device; a well-formed grace.
  const std::string path = "/api/v1/devices/" + dev + "/token";
  CHECK(c->request("POST", path, "", "", {{"Authorization", "Bearer " + old_token}}).status == 403);
  CHECK(c->request("POST", "/api/v1/devices/dev-nobody/token", "", "", admin).status == 404);
  CHECK(code(c->request("POST", path, R"({"previous_valid_s":-1})", "application/json", admin)) == "bad_field");
  CHECK(code(c->request("POST", path, R"({"previous_valid_s":"a day"})", "application/json", admin)) == "bad_field");

  // A new token with a 4 s grace and an expiry in 10 days.
  auto r = c->request("POST", path, R"({"previous_valid_s":4,"expires_in_days":10})", "application/json", admin);
  REQUIRE(r.status == 201);
  const json j = json::parse(r.body);
  const std::string new_token = j["token"];
  CHECK(j["device_id"] == dev);  // the same device
  CHECK(j["car_id"] == "car-r");
  CHECK(new_token != old_token);
  CHECK(!j["expires"].is_null());
  CHECK(!j["previous_token_valid_until"].is_null());
  // Both work within the grace (the agent may not have the new one yet).
  CHECK(upload(old_token, 2).status == 200);
  CHECK(upload(new_token, 3).status == 200);
  json devices = json::parse(c->get("/api/v1/devices", admin).body)["devices"];
  REQUIRE(devices.size() == 1);
  CHECK(devices[0]["previous_token_valid_until"] == j["previous_token_valid_until"]);
  CHECK(devices[0]["expires"] == j["expires"]);
  CHECK(metric_value(c->get("/metrics").body, "paxsense_device_tokens_expiring") == 1);  // the new token's expiry
  std::this_thread::sleep_for(std::chrono::milliseconds(4300));
  // Past it: the old token is refused, the new one goes on; the device and its summaries are one.
  r = upload(old_token, 4);
  CHECK(r.status == 401);
  CHECK(upload(new_token, 5).status == 200);
  devices = json::parse(c->get("/api/v1/devices", admin).body)["devices"];
  CHECK(devices[0]["previous_token_valid_until"].is_null());
  CHECK(metric_value(c->get("/metrics").body, "paxsense_summaries_stored") == 4);
  // A retry of seq 3 under the new token is a duplicate, as any retry.
  CHECK(json::parse(upload(new_token, 3).body)["duplicates"] == 1);

  // A leaked token: replaced with no grace, it stops at once; no expiry asked, none set.
  r = c->request("POST", path, R"({"previous_valid_s":0})", "application/json", admin);
  REQUIRE(r.status == 201);
  const std::string third = json::parse(r.body)["token"];
  CHECK(json::parse(r.body)["previous_token_valid_until"].is_null());
  CHECK(json::parse(r.body)["expires"].is_null());
  CHECK(upload(new_token, 6).status == 401);
  CHECK(upload(third, 6).status == 200);
  // A revoked device gets no new token.
  REQUIRE(c->request("DELETE", "/api/v1/devices/" + dev, "", "", admin).status == 200);
  CHECK(c->request("POST", path, "", "", admin).status == 404);
  CHECK(upload(third, 7).status == 401);
}

TEST_CASE("an agent takes a new token from its token file and uploads what it spooled under the old one", "[integration][agent][token]") {
  ServerFixture srv("rotate-agent");
  auto c = srv.client();
  const std::map<std::string, std::string> admin{{"Authorization", "Bearer " + srv.admin_key()}};
  const auto [dev, old_token] = srv.provision("car-s");
  // Three short rides to replay at full speed.
  const std::string rides = (srv.dir() / "rides.csv").string();
  {
    sim::Line line;
    line.dwell_s = 15;
    for (int k = 0; k < 3; ++k) line.segments.push_back({900.0 + 150 * k, 4, static_cast<std::uint64_t>(k + 5), 55, 30 * k});
    sim::LineSimulator s(builtin_car_class("metro-zhou2009"), line, sim::SimOptions{});
    std::ofstream out(rides);
    write_csv_header(out, true, false);
    ImuSample x;
    while (s.next(&x)) write_csv_sample(out, x, true, false);
  }
  // The old token stops at once: the agent's uploads are refused (401) and stay in its spool.
  auto r = c->request("POST", "/api/v1/devices/" + dev + "/token", R"({"previous_valid_s":0})", "application/json", admin);
  REQUIRE(r.status == 201);
  const std::string new_token = json::parse(r.body)["token"];
  const auto token_file = srv.dir() / "token";
  write_token(token_file, old_token);
  const std::string cfg = (srv.dir() / "agent.json").string();
  std::ofstream(cfg) << json{{"server_url", srv.url()}, {"token_file", token_file.string()}, {"ca_file", srv.ca_file()}, {"car_id", "car-s"},
                             {"device_id", dev}, {"spool_dir", (srv.dir() / "spool").string()}, {"backoff_initial_s", 0.05},
                             {"backoff_max_s", 0.3}, {"source", {{"type", "replay"}, {"file", rides}, {"realtime", false}}}}
                            .dump();
  Process agent({PAXSENSE_AGENT_BIN, "--config", cfg, "--exit-when-drained"}, (srv.dir() / "agent.log").string());
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (agent.log().find("upload failed, will retry: HTTP 401") == std::string::npos && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  REQUIRE(agent.log().find("upload failed, will retry: HTTP 401") != std::string::npos);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // more of the replay's summaries spooled meanwhile
  write_token(token_file, new_token);
  const auto rc = agent.wait(60);
  const std::string log = agent.log();
  INFO(log);
  REQUIRE(rc == std::optional<int>(0));
  CHECK(log.find("token file " + token_file.string() + " has a new token; using it from now on") != std::string::npos);
  std::size_t made = 0;
  for (std::size_t p = 0; (p = log.find(" summary seq ", p)) != std::string::npos; ++p) ++made;
  REQUIRE(made >= 3);
  CHECK(log.find("0 pending in spool, 0 quarantined, 0 dropped") != std::string::npos);
  // Every summary made is stored, under the device's one id.
  CHECK(metric_value(c->get("/metrics").body, "paxsense_summaries_stored") == static_cast<double>(made));
  const json car = json::parse(c->get("/api/v1/cars/car-s", admin).body);
  CHECK(car["latest_summary"]["device_id"] == dev);
}
