// Trains: PUT /api/v1/trains/{train_id}, GET /api/v1/trains, GET /api/v1/trains/{train_id}.
#include <nlohmann/json.hpp>

#include "common/summary/summary.hpp"
#include "common/util/time.hpp"
#include "server/api/api.hpp"
#include "server/api/views.hpp"
#include "server/feed/feed_hub.hpp"

namespace paxsense::server {

using nlohmann::json;

namespace {
json train_view(ApiContext& ctx, const TrainRow& t) {
  json cars = json::array();
  for (const auto& id : t.cars)
    if (auto c = ctx.store.car(id)) cars.push_back(car_view(ctx, *c, false));
  return {{"train_id", t.train_id}, {"updated", format_iso8601_ms(t.updated_ms)}, {"cars", cars}};
}
}  // namespace

void add_train_routes(Router& r, ApiContext& ctx) {
  r.add("PUT", "/api/v1/trains/{train_id}", [&ctx](Request& req) {
    if (auto deny = require_admin(ctx, req)) return *deny;
    const std::string id = req.params["train_id"];
    if (!valid_id(id)) return error_response(400, "bad_parameter", "'train_id' must be 1-32 chars of [A-Za-z0-9._-]");
    json j;
    Response err;
    if (!parse_json_body(req, &j, &err)) return err;
    if (!j.contains("cars") || !j["cars"].is_array() || j["cars"].size() > 64)
      return error_response(400, "bad_field", "'cars' must be an array of up to 64 car ids");
    std::vector<std::string> cars;
    for (const auto& c : j["cars"]) {
      if (!c.is_string() || !valid_id(c.get<std::string>())) return error_response(400, "bad_field", "'cars' must hold car ids");
      cars.push_back(c.get<std::string>());
    }
    try {
      ctx.store.put_train(id, cars);
    } catch (const Invalid& e) {
      return error_response(400, "bad_field", e.what());
    } catch (const Conflict& e) {
      return error_response(409, "conflict", e.what());
    }
    if (ctx.feed) ctx.feed->publish_train(id);
    return json_response(200, train_view(ctx, *ctx.store.train(id)));
  }, 8 * 1024);

  r.add("DELETE", "/api/v1/trains/{train_id}", [&ctx](Request& req) {
    if (auto deny = require_admin(ctx, req)) return *deny;
    try {
      ctx.store.delete_train(req.params["train_id"]);
    } catch (const NotFound& e) {
      return error_response(404, "not_found", e.what());
    }
    if (ctx.feed) ctx.feed->publish_train(req.params["train_id"]);
    return json_response(200, {{"train_id", req.params["train_id"]}, {"deleted", true}});
  });

  r.add("GET", "/api/v1/trains", [&ctx](Request& req) {
    if (auto deny = require_reader(ctx, req)) return *deny;
    json arr = json::array();
    for (const auto& t : ctx.store.trains()) arr.push_back(train_view(ctx, t));
    return json_response(200, {{"trains", arr}});
  });

  r.add("GET", "/api/v1/trains/{train_id}", [&ctx](Request& req) {
    if (auto deny = require_reader(ctx, req)) return *deny;
    auto t = ctx.store.train(req.params["train_id"]);
    if (!t) return error_response(404, "not_found", "no train '" + req.params["train_id"] + "'");
    return json_response(200, train_view(ctx, *t));
  });
}

}  // namespace paxsense::server
