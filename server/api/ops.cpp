// Operations: GET /healthz, GET /readyz, GET /metrics.
#include <nlohmann/json.hpp>

#include "server/api/api.hpp"

namespace paxsense::server {

void add_ops_routes(Router& r, ApiContext& ctx) {
  r.add("GET", "/healthz", [](Request&) { return json_response(200, {{"status", "ok"}}); });
  r.add("GET", "/readyz", [&ctx](Request&) {
    try {
      ctx.store.summary_count();
    } catch (const std::exception&) {
      return error_response(503, "not_ready", "database unavailable");
    }
    return json_response(200, {{"status", "ready"}});
  });
  r.add("GET", "/metrics", [&ctx](Request&) {
    Response res;
    res.content_type = "text/plain; version=0.0.4; charset=utf-8";
    res.body = ctx.metrics.render({{"paxsense_summaries_stored", static_cast<double>(ctx.store.summary_count())}});
    return res;
  });
}

}  // namespace paxsense::server
