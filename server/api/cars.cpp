// Cars and their devices: POST/GET /api/v1/cars, GET /api/v1/cars/{car_id},
// POST /api/v1/cars/{car_id}/devices, GET /api/v1/cars/{car_id}/summaries/{seq}, the car's
// calibration (POST: refit from uploaded rides; PUT: install a calibration file; DELETE: back to
// the class's model).
#include <nlohmann/json.hpp>

#include "common/estimate/calibration.hpp"
#include "common/estimate/estimator.hpp"
#include "common/summary/summary.hpp"
#include "common/util/time.hpp"
#include "common/vehicle/car_class.hpp"
#include "server/api/api.hpp"
#include "server/api/views.hpp"

namespace paxsense::server {

using nlohmann::json;

namespace {
// An admin's request about an existing car with a JSON body (the calibration routes): fills *car
// and *j, or returns the error response.
std::optional<Response> admin_car_json(ApiContext& ctx, Request& req, std::optional<CarRow>* car, json* j) {
  if (auto deny = require_admin(ctx, req)) return deny;
  *car = ctx.store.car(req.params["car_id"]);
  if (!*car) return error_response(404, "not_found", "no car '" + req.params["car_id"] + "'");
  Response err;
  if (!parse_json_body(req, j, &err)) return err;
  return std::nullopt;
}

// Stores a car's calibration in its canonical form and answers with it, and with whether the
// car's estimates run on its class's shared table (false: a table of its own, about 69 MB).
Response store_calibration(ApiContext& ctx, const CarRow& car, const estimate::Calibration& cal) {
  const std::string text = estimate::calibration_to_json(cal).dump();
  ctx.store.set_calibration(car.car_id, text);
  const bool shared = estimate::class_table_map(builtin_car_class(car.car_class), cal).has_value();
  return json_response(200, {{"car_id", car.car_id}, {"calibration", json::parse(text)}, {"class_table", shared}});
}
}  // namespace

void add_car_routes(Router& r, ApiContext& ctx) {
  r.add("POST", "/api/v1/cars", [&ctx](Request& req) {
    if (auto deny = require_admin(ctx, req)) return *deny;
    json j;
    Response err;
    if (!parse_json_body(req, &j, &err)) return err;
    for (const char* k : {"car_id", "label", "car_class"})
      if (!j.contains(k) || !j[k].is_string())
        return error_response(400, "bad_field", std::string("'") + k + "' must be a string");
    const std::string id = j["car_id"], label = j["label"], cls = j["car_class"];
    if (!valid_id(id)) return error_response(400, "bad_field", "'car_id' must be 1-32 chars of [A-Za-z0-9._-]");
    if (label.empty() || label.size() > 64) return error_response(400, "bad_field", "'label' must be 1-64 characters");
    try {
      builtin_car_class(cls);
    } catch (const CarClassError&) {
      std::string names;
      for (const auto& n : builtin_car_class_names()) names += (names.empty() ? "" : ", ") + n;
      return error_response(400, "bad_field", "unknown 'car_class' '" + cls + "' (known: " + names + ")");
    }
    try {
      ctx.store.create_car(id, label, cls);
    } catch (const Conflict& e) {
      return error_response(409, "conflict", e.what());
    }
    return json_response(201, car_view(ctx, *ctx.store.car(id), false));
  });

  r.add("GET", "/api/v1/cars", [&ctx](Request& req) {
    if (auto deny = require_reader(ctx, req)) return *deny;
    json arr = json::array();
    for (const auto& c : ctx.store.cars()) arr.push_back(car_view(ctx, c, false));
    return json_response(200, {{"cars", arr}});
  });

  r.add("GET", "/api/v1/cars/{car_id}", [&ctx](Request& req) {
    if (auto deny = require_reader(ctx, req)) return *deny;
    auto car = ctx.store.car(req.params["car_id"]);
    if (!car) return error_response(404, "not_found", "no car '" + req.params["car_id"] + "'");
    return json_response(200, car_view(ctx, *car, true));
  });

  r.add("PATCH", "/api/v1/cars/{car_id}", [&ctx](Request& req) {
    if (auto deny = require_admin(ctx, req)) return *deny;
    json j;
    Response err;
    if (!parse_json_body(req, &j, &err)) return err;
    std::string label, cls;
    if (j.contains("label")) {
      if (!j["label"].is_string() || j["label"].get<std::string>().empty() || j["label"].get<std::string>().size() > 64)
        return error_response(400, "bad_field", "'label' must be 1-64 characters");
      label = j["label"];
    }
    if (j.contains("car_class")) {
      if (!j["car_class"].is_string()) return error_response(400, "bad_field", "'car_class' must be a string");
      cls = j["car_class"];
      try {
        builtin_car_class(cls);
      } catch (const CarClassError&) {
        return error_response(400, "bad_field", "unknown 'car_class' '" + cls + "'");
      }
    }
    try {
      ctx.store.update_car(req.params["car_id"], label, cls);
    } catch (const NotFound& e) {
      return error_response(404, "not_found", e.what());
    } catch (const Invalid& e) {
      return error_response(409, "conflict", e.what());
    }
    return json_response(200, car_view(ctx, *ctx.store.car(req.params["car_id"]), false));
  });

  r.add("DELETE", "/api/v1/cars/{car_id}", [&ctx](Request& req) {
    if (auto deny = require_admin(ctx, req)) return *deny;
    try {
      ctx.store.retire_car(req.params["car_id"]);
    } catch (const NotFound& e) {
      return error_response(404, "not_found", e.what());
    }
    return json_response(200, car_view(ctx, *ctx.store.car(req.params["car_id"]), false));
  });

  r.add("POST", "/api/v1/cars/{car_id}/devices", [&ctx](Request& req) {
    if (auto deny = require_admin(ctx, req)) return *deny;
    std::optional<std::int64_t> expires;
    if (!req.body.empty()) {  // optional {"expires": …} or {"expires_in_days": …}
      json j;
      Response err;
      if (!parse_json_body(req, &j, &err) || !parse_expiry(j, &expires, &err)) return err;
    }
    try {
      auto [dev, token] = ctx.store.create_device(req.params["car_id"], expires);
      return json_response(201, {{"device_id", dev.device_id}, {"car_id", dev.car_id}, {"token", token},
                                 {"expires", opt_time(dev.expires_ms)},
                                 {"note", "the token is shown only once; it is stored hashed"}});
    } catch (const NotFound& e) {
      return error_response(404, "not_found", e.what());
    }
  });

  r.add("POST", "/api/v1/cars/{car_id}/calibration", [&ctx](Request& req) {
    std::optional<CarRow> car;
    json j;
    if (auto refused = admin_car_json(ctx, req, &car, &j)) return *refused;
    if (!j.contains("rides") || !j["rides"].is_array() || j["rides"].size() < 2 || j["rides"].size() > 50)
      return error_response(400, "bad_field", "'rides' must be an array of 2-50 {\"seq\", \"passengers\"} objects");
    std::vector<estimate::LabelledRide> rides;
    for (const auto& ride : j["rides"]) {
      if (!ride.is_object() || !ride.contains("seq") || !ride["seq"].is_number_unsigned() || !ride.contains("passengers") ||
          !ride["passengers"].is_number())
        return error_response(400, "bad_field", "each ride needs an unsigned 'seq' and a numeric 'passengers'");
      const auto seq = ride["seq"].get<std::uint64_t>();
      auto s = ctx.store.summary(car->car_id, seq);
      if (!s) return error_response(400, "bad_field", missing_summary_reason(ctx, car->car_id, seq));
      rides.push_back({s->summary, ride["passengers"].get<double>(), {}});  // uploads carry no segment id
    }
    // One fit at a time: it holds this request's I/O thread and a core for about half a second
    // per labelled ride, 0.7 s for a short ride's whole-ride spectrum (docs/performance.md), and
    // the same threads serve the fleet's uploads.
    if (ctx.calibrations_running.fetch_add(1) > 0) {
      --ctx.calibrations_running;
      Response busy = error_response(429, "calibration_busy", "another calibration is being fitted; try again when it has finished");
      busy.headers["Retry-After"] = "10";
      return busy;
    }
    struct Done {
      std::atomic<int>& running;
      ~Done() { --running; }
    } done{ctx.calibrations_running};
    try {
      return store_calibration(ctx, *car, estimate::calibrate(builtin_car_class(car->car_class), rides, ctx.estimation.options()));
    } catch (const estimate::CalibrationError& e) {
      return error_response(422, "calibration_failed", e.what());
    }
  }, 64 * 1024);

  // A calibration fitted elsewhere (the file `paxsense calibrate --out` writes), installed as is:
  // checked against the car's class and the physical ranges, stored in its canonical form.
  r.add("PUT", "/api/v1/cars/{car_id}/calibration", [&ctx](Request& req) {
    std::optional<CarRow> car;
    json j;
    if (auto refused = admin_car_json(ctx, req, &car, &j)) return *refused;
    estimate::Calibration cal;
    try {
      cal = estimate::calibration_from_json(j);
    } catch (const estimate::CalibrationError& e) {
      return error_response(400, "bad_field", e.what());
    }
    try {
      estimate::validate(cal, builtin_car_class(car->car_class));
    } catch (const estimate::CalibrationError& e) {
      return error_response(422, "calibration_rejected", e.what());
    }
    return store_calibration(ctx, *car, cal);
  }, 64 * 1024);

  // Back to the class's model: for a calibration that proved wrong, a car rebuilt, or before a
  // change of the car's class (refused while a calibration is in place).
  r.add("DELETE", "/api/v1/cars/{car_id}/calibration", [&ctx](Request& req) {
    if (auto deny = require_admin(ctx, req)) return *deny;
    bool removed = false;
    try {
      removed = ctx.store.clear_calibration(req.params["car_id"]);
    } catch (const NotFound& e) {
      return error_response(404, "not_found", e.what());
    }
    return json_response(200, {{"car_id", req.params["car_id"]}, {"calibration", nullptr}, {"removed", removed}});
  });

  r.add("GET", "/api/v1/cars/{car_id}/estimates", [&ctx](Request& req) {
    if (auto deny = require_reader(ctx, req)) return *deny;
    if (!ctx.store.car(req.params["car_id"])) return error_response(404, "not_found", "no car '" + req.params["car_id"] + "'");
    std::int64_t since = 0, until = 4102444800000LL;
    int limit = 100;
    for (const char* k : {"since", "until"}) {
      auto it = req.query.find(k);
      if (it == req.query.end()) continue;
      auto t = parse_iso8601_ms(it->second);
      if (!t) return error_response(400, "bad_parameter", std::string("'") + k + "' must be ISO 8601 (2026-12-13T08:00:00Z) or ms");
      (std::string(k) == "since" ? since : until) = *t;
    }
    if (auto it = req.query.find("limit"); it != req.query.end()) {
      const std::string& v = it->second;
      if (v.empty() || v.size() > 5 || v.find_first_not_of("0123456789") != std::string::npos || std::stoi(v) < 1 || std::stoi(v) > 10000)
        return error_response(400, "bad_parameter", "'limit' must be 1-10000");
      limit = std::stoi(v);
    }
    bool final_only = false;
    if (auto it = req.query.find("final"); it != req.query.end()) {
      if (it->second != "true" && it->second != "false") return error_response(400, "bad_parameter", "'final' must be true or false");
      final_only = it->second == "true";
    }
    json arr = json::array();
    for (const auto& e : ctx.store.estimates(req.params["car_id"], since, until, limit, final_only)) arr.push_back(estimate_view(e));
    return json_response(200, {{"car_id", req.params["car_id"]}, {"estimates", arr}});
  });

  r.add("GET", "/api/v1/cars/{car_id}/summaries/{seq}", [&ctx](Request& req) {
    if (auto deny = require_reader(ctx, req)) return *deny;
    const std::string& s = req.params["seq"];
    if (s.empty() || s.size() > 19 || s.find_first_not_of("0123456789") != std::string::npos)
      return error_response(400, "bad_parameter", "'seq' must be a non-negative integer");
    auto sum = ctx.store.summary(req.params["car_id"], std::stoull(s));
    if (!sum) return error_response(404, "not_found", missing_summary_reason(ctx, req.params["car_id"], std::stoull(s)));
    json j = sum->summary;
    j["received"] = format_iso8601_ms(sum->received_ms);
    return json_response(200, j);
  });
}

}  // namespace paxsense::server
