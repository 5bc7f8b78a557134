#include "server/api/api.hpp"

#include <nlohmann/json.hpp>

#include "common/db/sqlite.hpp"
#include "common/util/log_line.hpp"
#include "common/util/time.hpp"
#include "server/auth/auth.hpp"

namespace paxsense::server {

std::optional<Response> storage_error_response(ApiContext& ctx, const Request& req, const std::exception& e) {
  const auto* db_error = dynamic_cast<const db::SqliteError*>(&e);
  if (!db_error || !(db_error->is_full() || db_error->is_busy())) return std::nullopt;
  Response res;
  if (db_error->is_full()) {
    ++ctx.storage_full;
    // Once a minute in the log, not once a request: a fleet keeps uploading (and its agents keep
    // what is refused in their spools).
    const std::int64_t now = utc_now_ms();
    std::int64_t last = ctx.storage_full_logged_ms.load();
    if (now - last >= 60000 && ctx.storage_full_logged_ms.compare_exchange_strong(last, now))
      LogLine() << "paxsense-server: storage full: writes are refused with 503 (" << ctx.storage_full.load()
                << " so far; " << req.method << " " << req.path << ": " << e.what()
                << "); free disk space, raise --max-db-mb or shorten --retention-days";
    res = error_response(503, "storage_full", "the server cannot store data now (storage full); retry later");
    res.headers["Retry-After"] = "60";
  } else {
    res = error_response(503, "busy", "the database is busy; retry shortly");
    res.headers["Retry-After"] = "1";
  }
  return res;
}

void add_all_routes(Router& r, ApiContext& ctx) {
  r.set_error_mapper([&ctx](const Request& req, const std::exception& e) { return storage_error_response(ctx, req, e); });
  add_ops_routes(r, ctx);
  add_car_routes(r, ctx);
  add_train_routes(r, ctx);
  add_summary_routes(r, ctx);
  add_fleet_routes(r, ctx);
  add_feed_routes(r, ctx);
  add_gtfs_routes(r, ctx);
  add_fit_routes(r, ctx);
  add_static_routes(r, ctx);
}

std::optional<Response> require_reader(ApiContext& ctx, const Request& req) {
  const Principal p = authenticate(ctx.store, req);
  if (p.kind == Principal::Kind::kAdmin || p.kind == Principal::Kind::kViewer) return std::nullopt;
  if (p.kind == Principal::Kind::kDevice) return forbidden("device tokens may only upload summaries");
  if (ctx.options.public_read && !p.presented) return std::nullopt;
  return unauthorized(p);
}

std::optional<Response> require_feed_reader(ApiContext& ctx, const Request& req) {
  const Principal p = authenticate(ctx.store, req);
  if (p.kind == Principal::Kind::kAdmin || p.kind == Principal::Kind::kViewer) return std::nullopt;
  if (p.kind == Principal::Kind::kDevice) return forbidden("device tokens may only upload summaries");
  if ((ctx.options.public_read || ctx.options.public_feed) && !p.presented) return std::nullopt;
  return unauthorized(p);
}

std::optional<Response> require_admin(ApiContext& ctx, const Request& req) {
  const Principal p = authenticate(ctx.store, req);
  if (p.kind == Principal::Kind::kAdmin) return std::nullopt;
  if (p.kind == Principal::Kind::kNone) return unauthorized(p);
  return forbidden("this action needs an admin key");
}

bool parse_expiry(const nlohmann::json& j, std::optional<std::int64_t>* out, Response* err) {
  out->reset();
  const std::int64_t now = utc_now_ms();
  if (j.contains("expires") && j.contains("expires_in_days")) {
    *err = error_response(400, "bad_field", "give 'expires' or 'expires_in_days', not both");
    return false;
  }
  if (j.contains("expires")) {
    const auto t = j["expires"].is_string() ? parse_iso8601_ms(j["expires"].get<std::string>()) : std::nullopt;
    if (!t || *t <= now || *t > now + 3650LL * 86400000) {
      *err = error_response(400, "bad_field", "'expires' must be an ISO 8601 UTC time in the next 10 years (2027-06-30T00:00:00Z)");
      return false;
    }
    *out = *t;
  } else if (j.contains("expires_in_days")) {
    const auto& d = j["expires_in_days"];
    if (!d.is_number() || d.get<double>() <= 0 || d.get<double>() > 3650) {
      *err = error_response(400, "bad_field", "'expires_in_days' must be a number in (0, 3650]");
      return false;
    }
    *out = now + static_cast<std::int64_t>(d.get<double>() * 86400000.0);
  }
  return true;
}

bool parse_json_body(const Request& req, nlohmann::json* out, Response* err) {
  const std::string ct = req.header("content-type");
  if (ct.rfind("application/json", 0) != 0) {
    *err = error_response(415, "unsupported_media_type", "send Content-Type: application/json");
    return false;
  }
  try {
    *out = nlohmann::json::parse(req.body);
  } catch (const nlohmann::json::exception&) {  // parse_error, and out_of_range for a number overflow
    *err = error_response(400, "bad_json", "request body is not valid JSON");
    return false;
  }
  if (!out->is_object()) {
    *err = error_response(400, "bad_json", "request body must be a JSON object");
    return false;
  }
  return true;
}

}  // namespace paxsense::server
