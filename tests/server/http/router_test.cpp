#include "common/db/sqlite.hpp"
#include "server/api/api.hpp"
#include "server/http/router.hpp"

#include <catch2/catch.hpp>
#include <stdexcept>
#include <nlohmann/json.hpp>

using namespace paxsense::server;

TEST_CASE("router matches patterns, methods and parameters", "[router]") {
  Router r;
  r.add("GET", "/api/v1/cars/{car_id}", [](Request& q) { return json_response(200, {{"id", q.params["car_id"]}}); });
  r.add("POST", "/api/v1/cars", [](Request&) { return json_response(201, {}); }, 1234);
  r.add("GET", "/boom", [](Request&) -> Response { throw std::runtime_error("secret detail"); });
  Request q;
  q.method = "GET";
  q.path = "/api/v1/cars/c%201";
  auto res = r.dispatch(q);
  CHECK(res.status == 200);
  CHECK(nlohmann::json::parse(res.body)["id"] == "c%201");
  q.path = "/api/v1/cars";
  CHECK(r.dispatch(q).status == 405);
  CHECK(r.dispatch(q).headers.at("Allow") == "POST");
  q.path = "/api/v1/nothing";
  res = r.dispatch(q);
  CHECK(res.status == 404);
  CHECK(nlohmann::json::parse(res.body)["error"]["code"] == "not_found");
  q.path = "/boom";
  res = r.dispatch(q);
  CHECK(res.status == 500);
  CHECK(res.body.find("secret") == std::string::npos);
  CHECK(r.body_limit("POST", "/api/v1/cars") == 1234);
  CHECK(r.body_limit("DELETE", "/api/v1/cars") == 0);
}

TEST_CASE("a database that cannot grow or is busy is the client's 503, other errors a 500", "[router]") {
  Store store(":memory:");
  Metrics metrics;
  EstimationService est(store, metrics);
  ApiContext ctx{store, metrics, ApiOptions{}, est};
  Router r;
  r.set_error_mapper([&ctx](const Request& q, const std::exception& e) { return storage_error_response(ctx, q, e); });
  r.add("POST", "/full", [](Request&) -> Response { throw paxsense::db::SqliteError(13, "database or disk is full"); });
  r.add("POST", "/busy", [](Request&) -> Response { throw paxsense::db::SqliteError(5 | (1 << 8), "database is locked"); });
  r.add("POST", "/io", [](Request&) -> Response { throw paxsense::db::SqliteError(10, "disk I/O error"); });
  r.add("POST", "/other", [](Request&) -> Response { throw std::logic_error("bug"); });
  Request q;
  q.method = "POST";
  q.path = "/full";
  for (int i = 0; i < 3; ++i) {
    const Response res = r.dispatch(q);
    CHECK(res.status == 503);
    CHECK(nlohmann::json::parse(res.body)["error"]["code"] == "storage_full");
    CHECK(res.headers.at("Retry-After") == "60");
  }
  CHECK(ctx.storage_full == 3);
  CHECK(ctx.storage_full_logged_ms > 0);  // logged once; the next line is due a minute later
  q.path = "/busy";
  Response res = r.dispatch(q);
  CHECK(res.status == 503);
  CHECK(nlohmann::json::parse(res.body)["error"]["code"] == "busy");
  CHECK(res.headers.at("Retry-After") == "1");
  for (const char* path : {"/io", "/other"}) {
    q.path = path;
    res = r.dispatch(q);
    CHECK(res.status == 500);
    CHECK(nlohmann::json::parse(res.body)["error"]["code"] == "internal");
  }
  CHECK(ctx.storage_full == 3);
}

TEST_CASE("responses stay valid JSON when they echo invalid UTF-8", "[router]") {
  // Found by the request-path fuzzer: GET /api/v1/cars/%C0 echoed the id and the dump threw.
  const Response r = error_response(404, "not_found", "no car '\xc0'");
  CHECK(r.status == 404);
  CHECK_NOTHROW(nlohmann::json::parse(r.body));
}

TEST_CASE("a JSON body with an overflowing number is a 400, not a 500", "[router]") {
  // Found by the request-path fuzzer: nlohmann throws out_of_range.406, not parse_error.
  Request q;
  q.headers["content-type"] = "application/json";
  q.body = "87553333333367111e10333673331";
  nlohmann::json j;
  Response err;
  CHECK_FALSE(parse_json_body(q, &j, &err));
  CHECK(err.status == 400);
}

TEST_CASE("targets are split and percent-decoded", "[router]") {
  std::string path;
  std::map<std::string, std::string> q;
  REQUIRE(parse_target("/a%2Fb/c?x=1&y=a+b&z=%41", &path, &q));
  CHECK(path == "/a/b/c");
  CHECK(q["x"] == "1");
  CHECK(q["y"] == "a b");
  CHECK(q["z"] == "A");
  CHECK_FALSE(parse_target("/bad%2", &path, &q));
  CHECK_FALSE(parse_target("/bad%zz", &path, &q));
}
