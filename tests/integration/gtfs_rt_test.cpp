// GTFS-realtime VehiclePositions against a real server, decoded by an independent consumer
// (Google's gtfs-realtime-bindings from npm, run with node): versions, carriage order and
// sequence, -1 for cars without data (none, or a poor fit), Last-Modified / If-Modified-Since, ?format=json.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>

#include "common/summary/codec.hpp"
#include "integration/server_fixture.hpp"
#include "support/flat_summary.hpp"
#include "support/simulated_ride.hpp"
#include "test_paths.hpp"

using namespace paxsense;
using namespace paxsense::testing;
using nlohmann::json;

namespace {
json decode_with_node(const ServerFixture& srv, const std::string& pb) {
  const auto file = srv.dir() / "feed.pb";
  std::ofstream(file, std::ios::binary) << pb;
  const auto out = srv.dir() / "decoded.json";
  Process node({"/usr/bin/env", "node", std::string(PAXSENSE_SOURCE_DIR) + "/tests/js/decode_gtfs_rt.cjs", file.string()}, out.string());
  const auto rc = node.wait(60);
  std::ifstream in(out);
  std::stringstream ss;
  ss << in.rdbuf();
  INFO("node said: " << ss.str());
  REQUIRE(rc == std::optional<int>(0));
  return json::parse(ss.str());
}
}  // namespace

TEST_CASE("GTFS-realtime vehicle positions decode with gtfs-realtime-bindings", "[integration][gtfs]") {
  ServerFixture srv("gtfs", {"--public-feed"});
  auto [dev1, tok1] = srv.provision("car-1");
  auto [dev2, tok2] = srv.provision("car-2");
  srv.provision("car-3");
  auto c = srv.client();
  const std::map<std::string, std::string> admin{{"Authorization", "Bearer " + srv.admin_key()}};
  REQUIRE(c->request("PUT", "/api/v1/trains/T1", R"({"cars":["car-3","car-1","car-2"]})", "application/json", admin).status == 200);
  REQUIRE(c->request("PUT", "/api/v1/trains/T2", R"({"cars":[]})", "application/json", admin).status == 200);
  // car-1: a simulated ride of its class, which the model explains. car-2: a flat spectrum, which
  // it does not (poor_fit): riders get no data for it.
  PsdSummary ride = simulated_ride_summary(builtin_car_class("metro-zhou2009"), {1800, 4, 5, 60, 90}, 0.0, 6);
  ride.device_id = dev1;
  ride.car_id = "car-1";
  ride.seq = 1;
  const auto wire = encode_summary(ride);
  REQUIRE(c->request("POST", "/api/v1/summaries", std::string(wire.begin(), wire.end()), kSummaryContentType,
                     {{"Authorization", "Bearer " + tok1}}).status == 200);
  auto car1 = json::parse(c->get("/api/v1/cars/car-1", admin).body);
  REQUIRE(car1["estimate"].is_object());
  CHECK(car1["estimate"]["poor_fit"] == false);
  REQUIRE(c->request("POST", "/api/v1/summaries", flat_summary_wire(dev2, "car-2", 1, 3e-4), kSummaryContentType,
                     {{"Authorization", "Bearer " + tok2}}).status == 200);
  const auto car2 = json::parse(c->get("/api/v1/cars/car-2", admin).body);
  REQUIRE(car2["estimate"].is_object());
  CHECK(car2["estimate"]["poor_fit"] == true);

  auto r = c->get("/gtfs-rt/vehicle-positions.pb");  // public feed: no key
  REQUIRE(r.status == 200);
  CHECK(r.header("content-type") == "application/x-protobuf");
  const std::string last_modified = r.header("last-modified");
  CHECK(last_modified.size() == 29);
  json feed = decode_with_node(srv, r.body);
  CHECK(feed["header"]["gtfsRealtimeVersion"] == "2.0");
  CHECK(feed["header"].value("incrementality", "FULL_DATASET") == "FULL_DATASET");
  CHECK(feed["header"]["timestamp"].get<double>() > 1.7e9);
  REQUIRE(feed["entity"].size() == 2);
  json t1 = feed["entity"][0]["id"] == "T1" ? feed["entity"][0] : feed["entity"][1];
  json v = t1["vehicle"];
  CHECK(v["vehicle"]["id"] == "T1");
  REQUIRE(v["multiCarriageDetails"].size() == 3);
  const char* order[] = {"car-3", "car-1", "car-2"};
  for (int i = 0; i < 3; ++i) {
    const json& cd = v["multiCarriageDetails"][i];
    CHECK(cd["id"] == order[i]);
    CHECK(cd["carriageSequence"] == i + 1);
    CHECK(cd["hasOccupancyPercentage"] == true);
  }
  // car-1 has an estimate; the others have no data (-1): car-3 none, car-2 a poor fit.
  const json& with = v["multiCarriageDetails"][1];
  CHECK(with["occupancyStatus"] == car1["estimate"]["occupancy_status"]);
  CHECK(with["occupancyPercentage"].get<double>() == Approx(car1["estimate"]["load_percent"].get<double>()).margin(0.6));
  CHECK(v["multiCarriageDetails"][0]["occupancyStatus"] == "NO_DATA_AVAILABLE");
  CHECK(v["multiCarriageDetails"][0]["occupancyPercentage"] == -1);
  CHECK(v["multiCarriageDetails"][2]["occupancyStatus"] == "NO_DATA_AVAILABLE");
  CHECK(v["multiCarriageDetails"][2]["occupancyPercentage"] == -1);
  // The train's occupancy is that of its cars with data.
  CHECK(v["occupancyStatus"] == car1["estimate"]["occupancy_status"]);
  CHECK(v["occupancyPercentage"].get<double>() == Approx(car1["estimate"]["load_percent"].get<double>()).margin(0.6));
  json t2 = feed["entity"][0]["id"] == "T2" ? feed["entity"][0] : feed["entity"][1];
  CHECK(t2["vehicle"]["occupancyStatus"] == "NO_DATA_AVAILABLE");
  CHECK_FALSE(t2["vehicle"].contains("occupancyPercentage"));

  // Conditional GET: unchanged → 304 without a body; a newer estimate → 200 again.
  auto nm = c->get("/gtfs-rt/vehicle-positions.pb", {{"If-Modified-Since", last_modified}});
  CHECK(nm.status == 304);
  CHECK(nm.body.empty());
  CHECK(c->get("/gtfs-rt/vehicle-positions.pb", {{"If-Modified-Since", "Thu, 01 Jan 2015 00:00:00 GMT"}}).status == 200);

  // JSON for debugging, with the proto's field names.
  auto js = c->get("/gtfs-rt/vehicle-positions.pb?format=json");
  REQUIRE(js.status == 200);
  json j = json::parse(js.body);
  CHECK(j["header"]["gtfs_realtime_version"] == "2.0");
  CHECK(j["entity"].size() == 2);
  CHECK(c->get("/gtfs-rt/vehicle-positions.pb?format=xml").status == 400);
}

TEST_CASE("GTFS-realtime needs a key unless the feed is public", "[integration][gtfs]") {
  ServerFixture srv("gtfs-keyed");
  auto c = srv.client();
  CHECK(c->get("/gtfs-rt/vehicle-positions.pb").status == 401);
  CHECK(c->get("/gtfs-rt/vehicle-positions.pb", {{"Authorization", "Bearer " + srv.admin_key()}}).status == 200);
}
