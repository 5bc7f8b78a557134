// The REST API against a real server: auth boundaries, bad input, idempotent ingest, fleet
// administration, public reads, rate limits, online backup, credentials that expire.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <map>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "common/summary/codec.hpp"
#include "common/util/time.hpp"
#include "server/store/store.hpp"
#include "support/flat_summary.hpp"
#include "integration/server_fixture.hpp"
#include "test_paths.hpp"

using namespace paxsense;
using namespace paxsense::testing;
using nlohmann::json;

namespace {
std::string wire_of(const std::string& dev, const std::string& car, std::uint64_t seq) {
  return testing::flat_summary_wire(dev, car, seq, 2e-4);
}
std::string code(const net::HttpResponse& r) { return json::parse(r.body)["error"]["code"]; }
// Estimates computed on ingest so far, both outcomes, from /metrics.
long estimates_computed(net::HttpClient& c) {
  const std::string m = c.get("/metrics").body;
  return std::lround(metric_value(m, "paxsense_estimates_total{outcome=\"ok\"}") + metric_value(m, "paxsense_estimates_total{outcome=\"failed\"}"));
}
}  // namespace

TEST_CASE("API auth boundaries and bad input", "[integration][api]") {
  ServerFixture srv("api");
  auto [dev_a, tok_a] = srv.provision("car-a");
  auto [dev_b, tok_b] = srv.provision("car-b");
  auto c = srv.client();
  const std::map<std::string, std::string> admin{{"Authorization", "Bearer " + srv.admin_key()}};
  const std::map<std::string, std::string> device{{"Authorization", "Bearer " + tok_a}};
  const std::string ct = kSummaryContentType;

  // Reads need a key; a device token cannot read; a wrong key is unknown.
  CHECK(c->get("/api/v1/cars").status == 401);
  CHECK(c->get("/api/v1/cars", device).status == 403);
  CHECK(c->get("/api/v1/cars", {{"Authorization", "Bearer pxk_wrong"}}).status == 401);
  CHECK(c->get("/api/v1/cars", admin).status == 200);
  // Devices cannot administer; nobody can without a key.
  CHECK(c->request("POST", "/api/v1/cars", R"({"car_id":"x","label":"x","car_class":"metro-zhou2009"})", "application/json", device).status == 403);
  CHECK(c->request("PUT", "/api/v1/trains/t1", R"({"cars":["car-a"]})", "application/json").status == 401);

  // Ingest: only device tokens, only for their own car, idempotent by (device, seq).
  CHECK(c->request("POST", "/api/v1/summaries", wire_of(dev_a, "car-a", 1), ct, admin).status == 403);
  auto r = c->request("POST", "/api/v1/summaries", wire_of(dev_a, "car-a", 1) + wire_of(dev_a, "car-a", 2), ct, device);
  REQUIRE(r.status == 200);
  CHECK(json::parse(r.body)["stored"] == 2);
  const long estimated = estimates_computed(*c);
  CHECK(estimated == 2);
  r = c->request("POST", "/api/v1/summaries", wire_of(dev_a, "car-a", 2), ct, device);
  REQUIRE(r.status == 200);
  CHECK(json::parse(r.body)["duplicates"] == 1);
  CHECK(json::parse(r.body)["results"][0]["status"] == "duplicate");
  CHECK(estimates_computed(*c) == estimated);  // a retried summary is not estimated again
  r = c->request("POST", "/api/v1/summaries", wire_of(dev_a, "car-a", 2) + wire_of(dev_a, "car-a", 3), ct, device);
  REQUIRE(r.status == 200);
  CHECK(json::parse(r.body)["stored"] == 1);
  CHECK(json::parse(r.body)["duplicates"] == 1);
  CHECK(estimates_computed(*c) == estimated + 1);  // only the new one
  // The answer, written without a JSON document, is the document's compact form.
  const json expected = {{"stored", 1}, {"duplicates", 1},
                         {"results", json::array({{{"seq", 2}, {"status", "duplicate"}}, {{"seq", 3}, {"status", "stored"}}})}};
  CHECK(r.body == expected.dump());
  r = c->request("POST", "/api/v1/summaries", wire_of(dev_b, "car-b", 1), ct, device);
  CHECK(r.status == 403);
  r = c->request("POST", "/api/v1/summaries", wire_of(dev_a, "car-b", 3), ct, device);
  CHECK(r.status == 403);

  // Malformed bodies are refused precisely and nothing is stored.
  CHECK(c->request("POST", "/api/v1/summaries", wire_of(dev_a, "car-a", 5), "application/json", device).status == 415);
  std::string bad = wire_of(dev_a, "car-a", 6);
  bad[20] ^= 0x55;
  r = c->request("POST", "/api/v1/summaries", bad, ct, device);
  CHECK(r.status == 400);
  CHECK(code(r) == "bad_summary.bad_checksum");
  r = c->request("POST", "/api/v1/summaries", wire_of(dev_a, "car-a", 7).substr(0, 100), ct, device);
  CHECK(r.status == 400);
  CHECK(code(r) == "bad_summary.truncated");
  r = c->request("POST", "/api/v1/summaries", std::string(300 * 1024, 'P'), ct, device);
  CHECK(r.status == 413);

  // Bad JSON and fields on admin routes.
  c = srv.client();
  r = c->request("POST", "/api/v1/cars", "{not json", "application/json", admin);
  CHECK(r.status == 400);
  CHECK(code(r) == "bad_json");
  r = c->request("POST", "/api/v1/cars", R"({"car_id":"a'; DROP TABLE cars;--","label":"x","car_class":"metro-zhou2009"})", "application/json", admin);
  CHECK(r.status == 400);
  r = c->request("POST", "/api/v1/cars", R"({"car_id":"car-a","label":"x","car_class":"metro-zhou2009"})", "application/json", admin);
  CHECK(r.status == 409);
  r = c->request("POST", "/api/v1/cars", R"({"car_id":"car-z","label":"x","car_class":"no-such-class"})", "application/json", admin);
  CHECK(r.status == 400);
  r = c->request("PUT", "/api/v1/trains/t1", R"({"cars":["car-a","car-missing"]})", "application/json", admin);
  CHECK(r.status == 400);
  r = c->request("PUT", "/api/v1/trains/t1", R"({"cars":["car-b","car-a"]})", "application/json", admin);
  REQUIRE(r.status == 200);
  CHECK(json::parse(r.body)["cars"][0]["car_id"] == "car-b");
  CHECK(json::parse(r.body)["cars"][1]["position"] == 2);
  CHECK(c->get("/api/v1/trains/t1", admin).status == 200);
  CHECK(c->get("/api/v1/trains/nope", admin).status == 404);
  CHECK(c->get("/api/v1/cars/car-a/summaries/abc", admin).status == 400);
  CHECK(c->get("/api/v1/cars/car-a/summaries/1", admin).status == 200);
  CHECK(c->get("/api/v1/no/such/route", admin).status == 404);
  CHECK(c->request("DELETE", "/api/v1/cars", "", "", admin).status == 405);
  CHECK(c->get("/healthz").status == 200);
  CHECK(c->get("/readyz").status == 200);

  // Still serving after all that; and the stored count is exactly the three accepted summaries.
  r = c->get("/metrics");
  CHECK(r.body.find("paxsense_summaries_stored 3") != std::string::npos);
  CHECK(r.header("content-type").find("text/plain; version=0.0.4") == 0);
}

TEST_CASE("fleet administration: viewer keys, revocation, retirement, lines", "[integration][api]") {
  ServerFixture srv("admin");
  auto [dev_a, tok_a] = srv.provision("car-a");
  auto [dev_b, tok_b] = srv.provision("car-b");
  auto c = srv.client();
  const std::map<std::string, std::string> admin{{"Authorization", "Bearer " + srv.admin_key()}};
  const std::string ct = kSummaryContentType;

  // A viewer key reads but cannot write; once revoked it is refused.
  const std::int64_t key_made_from = utc_now_ms() - 1000;  // (the server runs on this machine's clock)
  auto r = c->request("POST", "/api/v1/keys", R"({"role":"viewer","label":"signage"})", "application/json", admin);
  REQUIRE(r.status == 201);
  const auto key = json::parse(r.body);
  const std::map<std::string, std::string> viewer{{"Authorization", "Bearer " + key["key"].get<std::string>()}};
  CHECK(c->get("/api/v1/cars", viewer).status == 200);
  CHECK(c->get("/api/v1/devices", viewer).status == 200);
  CHECK(c->request("PUT", "/api/v1/trains/t1", R"({"cars":["car-a"]})", "application/json", viewer).status == 403);
  CHECK(c->request("POST", "/api/v1/keys", R"({"role":"admin"})", "application/json", viewer).status == 403);
  CHECK(c->request("POST", "/api/v1/keys", R"({"role":"root"})", "application/json", admin).status == 400);
  // The key list, for an audit: admins only, every key with its label, never a key itself.
  CHECK(c->get("/api/v1/keys").status == 401);
  CHECK(c->get("/api/v1/keys", viewer).status == 403);
  auto key_entry = [&](const std::string& id) {
    r = c->get("/api/v1/keys", admin);
    INFO(r.body);
    REQUIRE(r.status == 200);
    CHECK(r.body.find(key["key"].get<std::string>()) == std::string::npos);
    CHECK(r.body.find(srv.admin_key()) == std::string::npos);
    json found;
    int admins = 0;
    const json keys = json::parse(r.body)["keys"];
    for (const auto& k : keys) {
      CHECK(!k.contains("key"));
      admins += k["role"] == "admin" && k["active"] == true;
      if (k["key_id"] == id) found = k;
    }
    CHECK(admins >= 1);  // the server's own admin key
    return found;
  };
  json listed = key_entry(key["key_id"]);
  CHECK(listed["role"] == "viewer");
  CHECK(listed["label"] == "signage");
  CHECK(listed["active"] == true);
  CHECK(listed["revoked"].is_null());
  CHECK(listed["created"].is_string());
  // When each key was last used, for finding keys nobody uses: the viewer key's requests above,
  // none for a key made and never presented.
  REQUIRE(listed["last_used"].is_string());
  const auto used = parse_iso8601_ms(listed["last_used"].get<std::string>());
  REQUIRE(used);
  CHECK(*used >= key_made_from);
  CHECK(*used <= utc_now_ms() + 1000);
  r = c->request("POST", "/api/v1/keys", R"({"role":"viewer","label":"spare"})", "application/json", admin);
  REQUIRE(r.status == 201);
  const json spare = key_entry(json::parse(r.body)["key_id"]);
  CHECK(spare["last_used"].is_null());
  CHECK(spare["active"] == true);
  CHECK(c->request("DELETE", "/api/v1/keys/" + key["key_id"].get<std::string>(), "", "", admin).status == 200);
  CHECK(c->get("/api/v1/cars", viewer).status == 401);
  listed = key_entry(key["key_id"]);
  CHECK(listed["active"] == false);
  CHECK(listed["revoked"].is_string());

  // Device health after an upload; a revoked device cannot upload.
  REQUIRE(c->request("POST", "/api/v1/summaries", wire_of(dev_a, "car-a", 1), ct,
                     {{"Authorization", "Bearer " + tok_a}, {"X-Paxsense-Spool-Depth", "3"}, {"X-Paxsense-Drops", "1"},
                      {"X-Paxsense-Agent-Version", "9.9"},
                      // A Pi's clock 3 h 20 min behind before NTP: the server says so.
                      {"X-Paxsense-Clock-Ms", std::to_string(paxsense::utc_now_ms() - 12'000'000)}, {"X-Paxsense-Clock-Synced", "0"}})
              .status == 200);
  r = c->get("/api/v1/devices", admin);
  bool seen = false;
  const json devices = json::parse(r.body)["devices"];
  for (const auto& d : devices)
    if (d["device_id"] == dev_a) {
      seen = true;
      CHECK(d["spool_depth"] == 3);
      CHECK(d["drops"] == 1);
      CHECK(d["agent_version"] == "9.9");
      CHECK(d["last_seen"].is_string());
      CHECK(d["clock_offset_s"].get<double>() == Approx(-12000).margin(10));
      CHECK(d["clock_synchronized"] == false);
    }
  CHECK(seen);
  {
    const json car_a = json::parse(c->get("/api/v1/cars/car-a", admin).body);
    CHECK(car_a["device"]["clock_offset_s"].get<double>() == Approx(-12000).margin(10));
    CHECK(car_a["device"]["clock_synchronized"] == false);
    // Counted for alerts: car-a's device (car-b's has reported no clock).
    std::string m = c->get("/metrics", admin).body;
    CHECK(metric_value(m, "paxsense_devices_clock_off") == 1);
    CHECK(metric_value(m, "paxsense_devices_clock_unsynchronized") == 1);
    // An upload without the clock headers leaves what the last one said; a later one replaces it.
    REQUIRE(c->request("POST", "/api/v1/summaries", wire_of(dev_a, "car-a", 5), ct, {{"Authorization", "Bearer " + tok_a}}).status == 200);
    CHECK(json::parse(c->get("/api/v1/cars/car-a", admin).body)["device"]["clock_synchronized"] == false);
    REQUIRE(c->request("POST", "/api/v1/summaries", wire_of(dev_a, "car-a", 6), ct,
                       {{"Authorization", "Bearer " + tok_a}, {"X-Paxsense-Clock-Ms", std::to_string(paxsense::utc_now_ms())},
                        {"X-Paxsense-Clock-Synced", "1"}})
                .status == 200);
    const json after = json::parse(c->get("/api/v1/cars/car-a", admin).body)["device"];
    CHECK(std::fabs(after["clock_offset_s"].get<double>()) < 10);
    CHECK(after["clock_synchronized"] == true);
    m = c->get("/metrics", admin).body;
    CHECK(metric_value(m, "paxsense_devices_clock_off") == 0);
    CHECK(metric_value(m, "paxsense_devices_clock_unsynchronized") == 0);
  }
  CHECK(c->request("DELETE", "/api/v1/devices/" + dev_a, "", "", admin).status == 200);
  CHECK(c->request("POST", "/api/v1/summaries", wire_of(dev_a, "car-a", 2), ct, {{"Authorization", "Bearer " + tok_a}}).status == 401);
  CHECK(c->request("DELETE", "/api/v1/devices/nope", "", "", admin).status == 404);

  // Trains, lines, car updates and retirement.
  REQUIRE(c->request("PUT", "/api/v1/trains/t1", R"({"cars":["car-a","car-b"]})", "application/json", admin).status == 200);
  REQUIRE(c->request("PUT", "/api/v1/trains/t2", R"({"cars":[]})", "application/json", admin).status == 200);
  r = c->request("PUT", "/api/v1/lines/red", R"({"name":"Red Line","trains":["t1","t2"]})", "application/json", admin);
  REQUIRE(r.status == 200);
  CHECK(json::parse(r.body)["trains"].size() == 2);
  CHECK(c->request("PUT", "/api/v1/lines/blue", R"({"name":"Blue","trains":["t1"]})", "application/json", admin).status == 409);
  CHECK(c->request("PUT", "/api/v1/lines/blue", R"({"name":"Blue","trains":["nope"]})", "application/json", admin).status == 400);
  CHECK(c->get("/api/v1/lines/red", admin).status == 200);
  CHECK(c->get("/api/v1/lines", admin).status == 200);
  r = c->request("PATCH", "/api/v1/cars/car-b", R"({"label":"B 2"})", "application/json", admin);
  REQUIRE(r.status == 200);
  CHECK(json::parse(r.body)["label"] == "B 2");
  CHECK(c->request("PATCH", "/api/v1/cars/car-b", R"({"car_class":"nope"})", "application/json", admin).status == 400);
  r = c->request("DELETE", "/api/v1/cars/car-b", "", "", admin);
  REQUIRE(r.status == 200);
  CHECK(json::parse(r.body)["retired"] == true);
  CHECK(json::parse(r.body)["train_id"].is_null());
  CHECK(c->request("POST", "/api/v1/summaries", wire_of(dev_b, "car-b", 1), ct, {{"Authorization", "Bearer " + tok_b}}).status == 401);
  CHECK(c->request("PATCH", "/api/v1/cars/car-b", R"({"label":"again"})", "application/json", admin).status == 409);
  CHECK(json::parse(c->get("/api/v1/trains/t1", admin).body)["cars"].size() == 1);
  CHECK(c->request("DELETE", "/api/v1/trains/t2", "", "", admin).status == 200);
  CHECK(c->get("/api/v1/trains/t2", admin).status == 404);

  // The access log says who made each change: the admin key's id, the device's id, "-" for a
  // request without a credential it knows (a revoked token's upload above).
  std::string admin_id;
  const json keys = json::parse(c->get("/api/v1/keys", admin).body)["keys"];
  for (const auto& k : keys)
    if (k["label"] == "initial admin key") admin_id = k["key_id"];
  REQUIRE(!admin_id.empty());
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // lines are written after the responses
  const std::string log = srv.process().log();
  auto has_line = [&](const std::string& method, const std::string& path, int status, const std::string& who) {
    const std::regex re("ts=\\S+ remote=\\S+ method=" + method + " path=" + path + " route=\\S+ status=" + std::to_string(status) +
                        " bytes=\\d+ us=\\d+ who=" + who + "\n");
    return std::regex_search(log, re);
  };
  CHECK(has_line("DELETE", "/api/v1/trains/t2", 200, admin_id));
  CHECK(has_line("POST", "/api/v1/summaries", 200, dev_a));
  CHECK(has_line("POST", "/api/v1/summaries", 401, "-"));
  CHECK(log.find(srv.admin_key()) == std::string::npos);
  CHECK(log.find(tok_a) == std::string::npos);
}

TEST_CASE("public read mode serves reads without a key but never writes", "[integration][api]") {
  ServerFixture srv("public", {"--public-read"});
  auto c = srv.client();
  CHECK(c->get("/api/v1/cars").status == 200);
  CHECK(c->request("POST", "/api/v1/cars", R"({"car_id":"x","label":"x","car_class":"metro-zhou2009"})", "application/json").status == 401);
}

TEST_CASE("rate limits answer 429 with Retry-After and recover", "[integration][api]") {
  ServerFixture srv("rate", {"--rate-limit-per-address", "5"});
  auto c = srv.client();
  int ok = 0, limited = 0;
  std::string retry;
  for (int i = 0; i < 40; ++i) {  // bounded: 40 requests
    const auto r = c->get("/healthz");
    if (r.status == 200) ++ok;
    if (r.status == 429) {
      ++limited;
      retry = r.header("retry-after");
      CHECK(code(r) == "rate_limited");
    }
  }
  CHECK(ok >= 5);
  CHECK(limited > 0);
  CHECK(!retry.empty());
  CHECK(std::stoi(retry) >= 1);
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));
  CHECK(c->get("/healthz").status == 200);
}

TEST_CASE("online backup copies a live database", "[integration][api]") {
  ServerFixture srv("backup");
  srv.provision("car-b1");
  const std::string out = (srv.dir() / "copy.db").string();
  auto run = [&](const std::string& log) {
    Process p({PAXSENSE_SERVER_BIN, "--db", (srv.dir() / "fleet.db").string(), "--backup-to", out}, (srv.dir() / log).string());
    const auto rc = p.wait(30);
    REQUIRE(rc);
    return *rc;
  };
  REQUIRE(run("backup1.log") == 0);
  paxsense::server::Store copy(out);
  CHECK(copy.car("car-b1"));
  CHECK(run("backup2.log") == 1);  // never overwrites
}

TEST_CASE("credentials with an expiry are refused once it has passed", "[integration][api]") {
  ServerFixture srv("api-expiry");
  auto c = srv.client();
  const std::map<std::string, std::string> admin{{"Authorization", "Bearer " + srv.admin_key()}};
  REQUIRE(c->request("POST", "/api/v1/cars", R"({"car_id":"car-x","label":"x","car_class":"metro-zhou2009"})", "application/json", admin).status == 201);
  const std::string soon = format_iso8601_ms(utc_now_ms() + 1500);
  auto k = c->request("POST", "/api/v1/keys", R"({"role":"viewer","label":"short","expires":")" + soon + "\"}", "application/json", admin);
  REQUIRE(k.status == 201);
  CHECK(json::parse(k.body)["expires"] == soon);
  const std::map<std::string, std::string> viewer{{"Authorization", "Bearer " + json::parse(k.body)["key"].get<std::string>()}};
  auto d = c->request("POST", "/api/v1/cars/car-x/devices", R"({"expires":")" + soon + "\"}", "application/json", admin);
  REQUIRE(d.status == 201);
  const std::string dev = json::parse(d.body)["device_id"], tok = json::parse(d.body)["token"];
  const std::map<std::string, std::string> device{{"Authorization", "Bearer " + tok}};
  // Both expire within two weeks: /metrics counts them for an alert. (The admin key never expires.)
  std::string m = c->get("/metrics").body;  // (well within the 1.5 s)
  CHECK(metric_value(m, "paxsense_api_keys_expiring") == 1);
  CHECK(metric_value(m, "paxsense_device_tokens_expiring") == 1);
  CHECK(metric_value(m, "paxsense_device_tokens_expired") == 0);
  CHECK(c->get("/api/v1/cars", viewer).status == 200);
  CHECK(c->request("POST", "/api/v1/summaries", wire_of(dev, "car-x", 1), kSummaryContentType, device).status == 200);
  std::this_thread::sleep_for(std::chrono::milliseconds(1700));
  // Past it: the car's token has expired (it can upload nothing); the key is no longer counted.
  m = c->get("/metrics").body;
  CHECK(metric_value(m, "paxsense_api_keys_expiring") == 0);
  CHECK(metric_value(m, "paxsense_device_tokens_expiring") == 0);
  CHECK(metric_value(m, "paxsense_device_tokens_expired") == 1);
  auto r = c->get("/api/v1/cars", viewer);
  CHECK(r.status == 401);
  CHECK(code(r) == "credential_expired");
  r = c->request("POST", "/api/v1/summaries", wire_of(dev, "car-x", 2), kSummaryContentType, device);
  CHECK(r.status == 401);
  CHECK(code(r) == "credential_expired");
  CHECK(json::parse(c->get("/api/v1/devices", admin).body)["devices"][0]["expires"] == soon);
  // The key list says the key has expired (not revoked).
  bool listed = false;
  const json keys = json::parse(c->get("/api/v1/keys", admin).body)["keys"];
  for (const auto& key : keys)
    if (key["key_id"] == json::parse(k.body)["key_id"]) {
      listed = true;
      CHECK(key["expires"] == soon);
      CHECK(key["active"] == false);
      CHECK(key["revoked"].is_null());
    }
  CHECK(listed);
  // Bad expiries are refused precisely.
  CHECK(code(c->request("POST", "/api/v1/keys", R"({"role":"viewer","expires":"2001-01-01T00:00:00Z"})", "application/json", admin)) == "bad_field");
  CHECK(code(c->request("POST", "/api/v1/keys", R"({"role":"viewer","expires_in_days":-1})", "application/json", admin)) == "bad_field");
  CHECK(code(c->request("POST", "/api/v1/keys", R"({"role":"viewer","expires":"soon"})", "application/json", admin)) == "bad_field");
  CHECK(c->request("POST", "/api/v1/keys", R"({"role":"viewer","expires_in_days":30})", "application/json", admin).status == 201);
}
