// Operations: GET /healthz, GET /readyz, GET /metrics.
#include <nlohmann/json.hpp>

#include "server/api/api.hpp"
#include "server/feed/feed_hub.hpp"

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
    std::map<std::string, double> gauges{{"paxsense_summaries_stored", static_cast<double>(ctx.store.summary_count())}};
    const auto s = ctx.feed ? ctx.feed->stats() : FeedHub::Stats{};
    if (ctx.feed) gauges["paxsense_websocket_clients"] = static_cast<double>(s.clients);
    res.body = ctx.metrics.render(gauges);
    if (ctx.feed) {
      res.body += "# HELP paxsense_feed_messages_total Feed messages handed to websocket connections.\n"
                  "# TYPE paxsense_feed_messages_total counter\npaxsense_feed_messages_total " + std::to_string(s.messages) +
                  "\n# HELP paxsense_feed_coalesced_total Feed updates replaced by a newer one before a slow client took them.\n"
                  "# TYPE paxsense_feed_coalesced_total counter\npaxsense_feed_coalesced_total " + std::to_string(s.coalesced) +
                  "\n# HELP paxsense_feed_slow_disconnects_total Feed clients disconnected for staying behind.\n"
                  "# TYPE paxsense_feed_slow_disconnects_total counter\npaxsense_feed_slow_disconnects_total " + std::to_string(s.slow_disconnects) +
                  "\n# HELP paxsense_feed_connects_total Websocket feed connections accepted.\n"
                  "# TYPE paxsense_feed_connects_total counter\npaxsense_feed_connects_total " + std::to_string(s.connects) + "\n";
    }
    if (const auto ck = ctx.store.wal_checkpoints()) {
      res.body += "# HELP paxsense_wal_checkpoints_total Checkpoints of the database's write-ahead log.\n"
                  "# TYPE paxsense_wal_checkpoints_total counter\npaxsense_wal_checkpoints_total " + std::to_string(ck->checkpoints) +
                  "\n# HELP paxsense_wal_checkpoint_failures_total WAL checkpoints that failed (the frames stay in the log; the next one retries).\n"
                  "# TYPE paxsense_wal_checkpoint_failures_total counter\npaxsense_wal_checkpoint_failures_total " + std::to_string(ck->failures) + "\n";
    }
    return res;
  });
}

}  // namespace paxsense::server
