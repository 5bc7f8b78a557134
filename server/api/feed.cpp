// The live feed's HTTP side: GET /api/v1/feed without an upgrade answers 426 (the websocket
// itself is served by FeedHub through the server's upgrade handler).
#include <nlohmann/json.hpp>

#include "server/api/api.hpp"

namespace paxsense::server {

void add_feed_routes(Router& r, ApiContext& ctx) {
  r.add("GET", "/api/v1/feed", [&ctx](Request& req) {
    if (auto deny = require_feed_reader(ctx, req)) return *deny;
    Response res = error_response(426, "upgrade_required", "the feed is a websocket: connect with Upgrade: websocket (see docs/feed.md)");
    res.headers["Upgrade"] = "websocket";
    res.headers["Connection"] = "Upgrade";
    return res;
  });
}

}  // namespace paxsense::server
