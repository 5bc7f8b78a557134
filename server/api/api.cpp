#include "server/api/api.hpp"

#include <nlohmann/json.hpp>

#include "server/auth/auth.hpp"

namespace paxsense::server {

void add_all_routes(Router& r, ApiContext& ctx) {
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
  return unauthorized();
}

std::optional<Response> require_feed_reader(ApiContext& ctx, const Request& req) {
  const Principal p = authenticate(ctx.store, req);
  if (p.kind == Principal::Kind::kAdmin || p.kind == Principal::Kind::kViewer) return std::nullopt;
  if (p.kind == Principal::Kind::kDevice) return forbidden("device tokens may only upload summaries");
  if ((ctx.options.public_read || ctx.options.public_feed) && !p.presented) return std::nullopt;
  return unauthorized();
}

std::optional<Response> require_admin(ApiContext& ctx, const Request& req) {
  const Principal p = authenticate(ctx.store, req);
  if (p.kind == Principal::Kind::kAdmin) return std::nullopt;
  if (p.kind == Principal::Kind::kNone) return unauthorized();
  return forbidden("this action needs an admin key");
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
