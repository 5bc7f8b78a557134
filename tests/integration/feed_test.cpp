// The websocket feed against a real server over TLS: keys, snapshot, live update after an
// upload, consist change, heartbeats, metrics, public signage mode and 1001 on shutdown.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "common/net/ws_client.hpp"
#include "common/summary/codec.hpp"
#include "common/summary/summary.hpp"
#include "integration/server_fixture.hpp"
#include "support/flat_summary.hpp"

using namespace paxsense;
using namespace paxsense::testing;
using nlohmann::json;

namespace {
net::HttpClientOptions ws_options(const ServerFixture& srv) {
  net::HttpClientOptions o;
  o.base_url = srv.url();
  o.ca_file = srv.ca_file();
  o.connect_timeout_s = 5;
  return o;
}

// The next message of a type (skipping heartbeats unless asked for), within timeout_s.
json next_of(net::WsClient& ws, const std::string& type, double timeout_s = 10) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    auto m = ws.read(std::chrono::duration<double>(end - std::chrono::steady_clock::now()).count());
    if (!m) break;
    json j = json::parse(*m);
    if (j["type"] == type) return j;
  }
  return nullptr;
}

int refused(const net::HttpClientOptions& o, const std::string& target, const std::map<std::string, std::string>& h = {}) {
  try {
    net::WsClient ws(o, target, h);
    return 101;
  } catch (const net::HttpError& e) {
    return net::WsClient::refused_status(e);
  }
}
}  // namespace

TEST_CASE("websocket feed: snapshot, live updates, heartbeats and shutdown", "[integration][feed]") {
  auto srv = std::make_unique<ServerFixture>("feed", std::vector<std::string>{"--feed-heartbeat", "0.5"});
  auto [dev1, tok1] = srv->provision("car-1");
  auto [dev2, tok2] = srv->provision("car-2");
  auto c = srv->client();
  const std::map<std::string, std::string> admin{{"Authorization", "Bearer " + srv->admin_key()}};
  REQUIRE(c->request("PUT", "/api/v1/trains/T1", R"({"cars":["car-2","car-1"]})", "application/json", admin).status == 200);
  const auto o = ws_options(*srv);

  CHECK(refused(o, "/api/v1/feed?train=T1") == 401);
  CHECK(refused(o, "/api/v1/feed?train=T1", {{"Authorization", "Bearer " + tok1}}) == 403);
  CHECK(refused(o, "/api/v1/feed?train=nope&key=" + srv->admin_key()) == 404);
  CHECK(refused(o, "/api/v1/other?key=" + srv->admin_key()) == 404);
  CHECK(c->get("/api/v1/feed", admin).status == 426);

  net::WsClient ws(o, "/api/v1/feed?train=T1&key=" + srv->admin_key());
  json snap = next_of(ws, "snapshot");
  REQUIRE(snap.is_object());
  CHECK(snap["version"] == 1);
  REQUIRE(snap["trains"][0]["cars"].size() == 2);
  CHECK(snap["trains"][0]["cars"][0]["car_id"] == "car-2");
  CHECK(snap["trains"][0]["cars"][0]["position"] == 1);
  CHECK(snap["trains"][0]["cars"][1]["estimate"].is_null());
  CHECK(next_of(ws, "heartbeat", 3).is_object());

  // An upload's estimate arrives as a car update.
  auto up = c->request("POST", "/api/v1/summaries", flat_summary_wire(dev1, "car-1", 1, 3e-4), kSummaryContentType,
                       {{"Authorization", "Bearer " + tok1}});
  REQUIRE(up.status == 200);
  json upd = next_of(ws, "car");
  REQUIRE(upd.is_object());
  CHECK(upd["car"]["car_id"] == "car-1");
  CHECK(upd["car"]["train_id"] == "T1");
  CHECK(upd["car"]["estimate"]["passengers"].is_number());
  CHECK(upd["car"]["last_upload"].is_string());

  // A consist change.
  REQUIRE(c->request("PUT", "/api/v1/trains/T1", R"({"cars":["car-1","car-2"]})", "application/json", admin).status == 200);
  json tr = next_of(ws, "train");
  REQUIRE(tr.is_object());
  CHECK(tr["train"]["cars"][0]["car_id"] == "car-1");

  // Subscribing by message, and a bad message gets an error, not a disconnect.
  ws.send(R"({"type":"subscribe","all":true})");
  json all = next_of(ws, "snapshot");
  REQUIRE(all.is_object());
  CHECK(all["selection"]["all"] == true);
  ws.send("{");
  CHECK(next_of(ws, "error")["code"] == "bad_json");
  CHECK(ws.is_open());

  auto metrics = c->get("/metrics").body;
  CHECK(metrics.find("paxsense_websocket_clients 1\n") != std::string::npos);
  CHECK(metrics.find("paxsense_feed_connects_total 1\n") != std::string::npos);

  // Shutdown closes the feed with 1001 (going away).
  srv.reset();
  while (ws.read(5)) {
  }
  CHECK_FALSE(ws.is_open());
  CHECK(ws.close_code() == 1001);
}

TEST_CASE("websocket feed: public signage mode needs no key, the REST API still does", "[integration][feed]") {
  ServerFixture srv("feed-public", {"--public-feed"});
  srv.provision("car-1");
  auto c = srv.client();
  REQUIRE(c->request("PUT", "/api/v1/trains/T1", R"({"cars":["car-1"]})", "application/json",
                     {{"Authorization", "Bearer " + srv.admin_key()}}).status == 200);
  net::WsClient ws(ws_options(srv), "/api/v1/feed?train=T1");
  CHECK(next_of(ws, "snapshot")["trains"][0]["train_id"] == "T1");
  CHECK(c->get("/api/v1/cars").status == 401);
  ws.close();
}
