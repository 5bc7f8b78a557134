// GTFS-realtime: GET /gtfs-rt/vehicle-positions.pb (protobuf; ?format=json for debugging),
// with Last-Modified and If-Modified-Since. Readable like the feed (a key, or --public-feed).
#include <nlohmann/json.hpp>

#include "common/util/time.hpp"
#include "server/api/api.hpp"
#include "server/gtfs/vehicle_positions.hpp"

namespace paxsense::server {

void add_gtfs_routes(Router& r, ApiContext& ctx) {
  r.add("GET", "/gtfs-rt/vehicle-positions.pb", [&ctx](Request& req) {
    if (auto deny = require_feed_reader(ctx, req)) return *deny;
    const std::string format = req.query.count("format") ? req.query.at("format") : "pb";
    if (format != "pb" && format != "json") return error_response(400, "bad_parameter", "'format' must be pb or json");
    const std::int64_t now = utc_now_ms();
    VehiclePositionsFeed f = vehicle_positions(ctx.store, now);
    const std::int64_t modified_s = f.last_modified_ms / 1000;
    Response res;
    res.headers["Last-Modified"] = format_http_date(modified_s * 1000);
    res.headers["Cache-Control"] = "no-cache";
    if (auto since = parse_http_date(req.header("if-modified-since")); since && modified_s * 1000 <= *since) {
      res.status = 304;
      res.content_type = format == "json" ? "application/json" : "application/x-protobuf";
      return res;
    }
    if (format == "json") {
      res.content_type = "application/json";
      res.body = std::move(f.json);
    } else {
      res.content_type = "application/x-protobuf";
      res.body = std::move(f.protobuf);
    }
    return res;
  });
}

}  // namespace paxsense::server
