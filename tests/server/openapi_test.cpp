// The OpenAPI document (docs/openapi.json) and the routes the server serves must agree.
#include <catch2/catch.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "server/api/api.hpp"
#include "test_paths.hpp"

using namespace paxsense::server;

TEST_CASE("every served route is documented and every documented route is served", "[openapi]") {
  std::ifstream f(std::string(PAXSENSE_SOURCE_DIR) + "/docs/openapi.json");
  REQUIRE(f);
  const auto doc = nlohmann::json::parse(f);
  CHECK(doc["openapi"] == "3.1.0");
  std::set<std::string> documented;
  for (const auto& [path, ops] : doc["paths"].items())
    for (const auto& [method, op] : ops.items()) {
      std::string m = method;
      for (char& c : m) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      documented.insert(m + " " + path);
      CHECK(op.contains("responses"));
    }
  Store store(":memory:");
  Metrics metrics;
  EstimationService est(store, metrics);
  ApiContext ctx{store, metrics, ApiOptions{}, est};
  Router router;
  add_all_routes(router, ctx);
  std::set<std::string> served;
  for (const auto& r : router.routes()) served.insert(r.method + " " + r.pattern);
  CHECK(served == documented);
}
