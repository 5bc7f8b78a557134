// Fleet administration: API keys, devices (health, revocation), lines.
//   POST/GET /api/v1/keys, DELETE /api/v1/keys/{key_id}, GET /api/v1/devices,
//   DELETE /api/v1/devices/{device_id}, PUT/GET /api/v1/lines/{line_id}, GET /api/v1/lines.
#include <nlohmann/json.hpp>

#include "common/summary/summary.hpp"
#include "common/util/time.hpp"
#include "server/api/api.hpp"
#include "server/api/views.hpp"

namespace paxsense::server {

using nlohmann::json;

namespace {
json opt_int(const std::optional<std::int64_t>& v) { return v ? json(*v) : json(nullptr); }
json line_view(const Store::LineRow& l) {
  return {{"line_id", l.line_id}, {"name", l.name}, {"trains", l.trains}, {"updated", format_iso8601_ms(l.updated_ms)}};
}
}  // namespace

void add_fleet_routes(Router& r, ApiContext& ctx) {
  r.add("POST", "/api/v1/keys", [&ctx](Request& req) {
    if (auto deny = require_admin(ctx, req)) return *deny;
    json j;
    Response err;
    if (!parse_json_body(req, &j, &err)) return err;
    if (!j.contains("role") || (j["role"] != "viewer" && j["role"] != "admin"))
      return error_response(400, "bad_field", "'role' must be \"viewer\" or \"admin\"");
    const std::string label = j.contains("label") && j["label"].is_string() ? j["label"].get<std::string>() : "";
    if (label.size() > 64) return error_response(400, "bad_field", "'label' must be at most 64 characters");
    std::optional<std::int64_t> expires;
    if (!parse_expiry(j, &expires, &err)) return err;
    std::string id;
    const std::string key = ctx.store.create_api_key_with_id(role_from_name(j["role"].get<std::string>()), label, &id, expires);
    return json_response(201, {{"key_id", id}, {"role", j["role"]}, {"key", key}, {"expires", opt_time(expires)},
                               {"note", "the key is shown only once; it is stored hashed"}});
  });

  // The keys for an audit, or to find the one to revoke: ids, roles, labels and dates, never a
  // key (each is stored as its hash only).
  r.add("GET", "/api/v1/keys", [&ctx](Request& req) {
    if (auto deny = require_admin(ctx, req)) return *deny;
    const std::int64_t now = utc_now_ms();
    json arr = json::array();
    for (const auto& k : ctx.store.api_keys())
      arr.push_back({{"key_id", k.key_id}, {"role", role_name(k.role)}, {"label", k.label},
                     {"created", format_iso8601_ms(k.created_ms)}, {"expires", opt_time(k.expires_ms)}, {"revoked", opt_time(k.revoked_ms)},
                     {"last_used", opt_time(k.last_used_ms)},
                     {"active", !k.revoked_ms && (!k.expires_ms || *k.expires_ms > now)}});
    return json_response(200, {{"keys", arr}});
  });

  r.add("DELETE", "/api/v1/keys/{key_id}", [&ctx](Request& req) {
    if (auto deny = require_admin(ctx, req)) return *deny;
    try {
      ctx.store.revoke_api_key(req.params["key_id"]);
    } catch (const NotFound& e) {
      return error_response(404, "not_found", e.what());
    }
    return json_response(200, {{"key_id", req.params["key_id"]}, {"revoked", true}});
  });

  r.add("GET", "/api/v1/devices", [&ctx](Request& req) {
    if (auto deny = require_reader(ctx, req)) return *deny;
    json arr = json::array();
    const std::int64_t now = utc_now_ms();
    for (const auto& d : ctx.store.devices())
      arr.push_back({{"device_id", d.device_id}, {"car_id", d.car_id}, {"created", format_iso8601_ms(d.created_ms)},
                     {"revoked", opt_time(d.revoked_ms)}, {"last_seen", opt_time(d.last_seen_ms)},
                     {"silent", !d.revoked_ms && device_silent(ctx, d, now)},
                     {"sensor_status", d.sensor_status ? json(*d.sensor_status) : json(nullptr)}, {"sensor_fault", sensor_fault(d)},
                     {"agent_version", d.agent_version ? json(*d.agent_version) : json(nullptr)}, {"spool_depth", opt_int(d.spool_depth)},
                     {"drops", opt_int(d.drops)}, {"expires", opt_time(d.expires_ms)},
                     {"previous_token_valid_until", d.previous_token_until_ms && *d.previous_token_until_ms > now ? opt_time(d.previous_token_until_ms) : json(nullptr)},
                     {"clock_offset_s", d.clock_offset_ms ? json(static_cast<double>(*d.clock_offset_ms) / 1000.0) : json(nullptr)},
                     {"clock_synchronized", d.clock_synced ? json(*d.clock_synced) : json(nullptr)}});
    return json_response(200, {{"devices", arr}});
  });

  // A new token for a device that keeps its id: for a token about to expire, or one that may have
  // leaked. The old token goes on working for previous_valid_s (default a day, so that the car's
  // agent can take the new one from its token file; 0: stops at once). The car's spooled
  // summaries carry its device id and stay valid.
  r.add("POST", "/api/v1/devices/{device_id}/token", [&ctx](Request& req) {
    if (auto deny = require_admin(ctx, req)) return *deny;
    std::optional<std::int64_t> expires;
    double previous_valid_s = 86400;
    if (!req.body.empty()) {  // optional {"expires" | "expires_in_days", "previous_valid_s"}
      json j;
      Response err;
      if (!parse_json_body(req, &j, &err) || !parse_expiry(j, &expires, &err)) return err;
      if (j.contains("previous_valid_s")) {
        const auto& v = j["previous_valid_s"];
        if (!v.is_number() || v.get<double>() < 0 || v.get<double>() > 30 * 86400)
          return error_response(400, "bad_field", "'previous_valid_s' must be a number of seconds in [0, 2592000]");
        previous_valid_s = v.get<double>();
      }
    }
    try {
      const std::int64_t until = utc_now_ms() + static_cast<std::int64_t>(previous_valid_s * 1000.0);
      auto [dev, token] = ctx.store.rotate_device_token(req.params["device_id"], expires, until);
      return json_response(201, {{"device_id", dev.device_id}, {"car_id", dev.car_id}, {"token", token},
                                 {"expires", opt_time(dev.expires_ms)}, {"previous_token_valid_until", opt_time(dev.previous_token_until_ms)},
                                 {"note", "the token is shown only once; it is stored hashed"}});
    } catch (const NotFound& e) {
      return error_response(404, "not_found", e.what());
    }
  });

  r.add("DELETE", "/api/v1/devices/{device_id}", [&ctx](Request& req) {
    if (auto deny = require_admin(ctx, req)) return *deny;
    try {
      ctx.store.revoke_device(req.params["device_id"]);
    } catch (const NotFound& e) {
      return error_response(404, "not_found", e.what());
    }
    return json_response(200, {{"device_id", req.params["device_id"]}, {"revoked", true}});
  });

  r.add("PUT", "/api/v1/lines/{line_id}", [&ctx](Request& req) {
    if (auto deny = require_admin(ctx, req)) return *deny;
    const std::string id = req.params["line_id"];
    if (!valid_id(id)) return error_response(400, "bad_parameter", "'line_id' must be 1-32 chars of [A-Za-z0-9._-]");
    json j;
    Response err;
    if (!parse_json_body(req, &j, &err)) return err;
    if (!j.contains("name") || !j["name"].is_string() || j["name"].get<std::string>().empty() || j["name"].get<std::string>().size() > 64)
      return error_response(400, "bad_field", "'name' must be 1-64 characters");
    if (!j.contains("trains") || !j["trains"].is_array() || j["trains"].size() > 500)
      return error_response(400, "bad_field", "'trains' must be an array of up to 500 train ids");
    std::vector<std::string> trains;
    for (const auto& t : j["trains"]) {
      if (!t.is_string() || !valid_id(t.get<std::string>())) return error_response(400, "bad_field", "'trains' must hold train ids");
      trains.push_back(t.get<std::string>());
    }
    try {
      ctx.store.put_line(id, j["name"].get<std::string>(), trains);
    } catch (const Invalid& e) {
      return error_response(400, "bad_field", e.what());
    } catch (const Conflict& e) {
      return error_response(409, "conflict", e.what());
    }
    return json_response(200, line_view(*ctx.store.line(id)));
  }, 32 * 1024);

  r.add("GET", "/api/v1/lines", [&ctx](Request& req) {
    if (auto deny = require_reader(ctx, req)) return *deny;
    json arr = json::array();
    for (const auto& l : ctx.store.lines()) arr.push_back(line_view(l));
    return json_response(200, {{"lines", arr}});
  });

  r.add("GET", "/api/v1/lines/{line_id}", [&ctx](Request& req) {
    if (auto deny = require_reader(ctx, req)) return *deny;
    auto l = ctx.store.line(req.params["line_id"]);
    if (!l) return error_response(404, "not_found", "no line '" + req.params["line_id"] + "'");
    return json_response(200, line_view(*l));
  });
}

}  // namespace paxsense::server
