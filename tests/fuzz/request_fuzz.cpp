// libFuzzer target: the server's request path (router → auth → JSON/wire decode → validate →
// store → estimate) must answer every input with a well-formed response and a status below
// 500, and never crash or leak. Built and run by scripts/fuzz.sh request.
//
// Input: byte 0 picks the route and method, byte 1 the credential, byte 2 the content type;
// the rest is the body (and, for GET routes, also the path parameter).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "common/estimate/speed_table.hpp"
#include "server/api/api.hpp"

using namespace paxsense::server;

namespace {
struct World {
  Store store{":memory:"};
  Metrics metrics;
  EstimationService estimation{store, metrics};
  ApiContext ctx{store, metrics, ApiOptions{}, estimation};
  Router router;
  std::string admin, device_token, device_id;
  World() {
    // Fuzzed sensor positions (and calibrations beyond the class table's loads) each want their
    // own estimator table (~69 MB): keep four, well inside the fuzzer's RSS limit.
    paxsense::estimate::set_speed_table_budget(std::size_t{300} << 20);
    add_all_routes(router, ctx);
    admin = store.create_api_key(Role::kAdmin, "fuzz");
    store.create_car("car-1", "Car 1", "metro-zhou2009");
    auto [d, t] = store.create_device("car-1");
    device_id = d.device_id;
    device_token = t;
  }
};
World& world() {
  static World* w = new World();  // never destroyed: libFuzzer exits without unwinding
  return *w;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 3) return 0;
  World& w = world();
  static const char* kRoutes[][2] = {
      {"POST", "/api/v1/summaries"}, {"POST", "/api/v1/cars"},        {"PUT", "/api/v1/trains/t1"},
      {"PUT", "/api/v1/lines/l1"},   {"POST", "/api/v1/keys"},        {"PATCH", "/api/v1/cars/car-1"},
      {"POST", "/api/v1/cars/car-1/calibration"}, {"GET", "/api/v1/cars/"}, {"GET", "/api/v1/cars/car-1/estimates?"},
      {"GET", "/api/v1/cars/car-1/summaries/"},   {"DELETE", "/api/v1/devices/"}, {"GET", "/"}};
  const auto& route = kRoutes[data[0] % (sizeof kRoutes / sizeof kRoutes[0])];
  Request req;
  req.method = route[0];
  const std::string body(reinterpret_cast<const char*>(data + 3), size - 3);
  req.target = route[1];
  if (req.method == "GET" || req.method == "DELETE") req.target += body.substr(0, 64);
  if (!parse_target(req.target, &req.path, &req.query)) return 0;
  const int cred = data[1] % 4;
  if (cred == 1) req.headers["authorization"] = "Bearer " + w.admin;
  if (cred == 2) req.headers["authorization"] = "Bearer " + w.device_token;
  if (cred == 3) req.headers["authorization"] = "Bearer " + body.substr(0, 40);
  static const char* kTypes[] = {"application/json", "application/vnd.paxsense.summary", "text/plain", ""};
  req.headers["content-type"] = kTypes[data[2] % 4];
  req.body = body;
  req.remote_address = "127.0.0.1";
  const Response res = w.router.dispatch(req);
  if (res.status < 200 || res.status >= 500) std::abort();
  if (res.content_type == "application/json") (void)nlohmann::json::parse(res.body);  // throws (and aborts) if malformed
  return 0;
}
