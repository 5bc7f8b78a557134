// Operations: GET /healthz, GET /readyz, GET /metrics.
#include <string>

#include <nlohmann/json.hpp>

#include "common/estimate/speed_table.hpp"
#include "common/util/time.hpp"
#include "common/util/version.hpp"
#include "server/api/api.hpp"
#include "server/api/views.hpp"
#include "server/feed/feed_hub.hpp"
#include "server/process_stats.hpp"

namespace paxsense::server {
namespace {
// One counter in the Prometheus text format: its HELP and TYPE lines and its value.
template <class N>
std::string counter(const char* name, const char* help, N value) {
  return exposition(name, "counter", help, static_cast<double>(value));
}
// "Expiring" in /metrics: within two weeks.
constexpr std::int64_t kExpiringWithinMs = 14LL * 86400000;
}  // namespace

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
    const auto tables = estimate::speed_table_cache_stats();
    gauges["paxsense_estimator_table_bytes"] = static_cast<double>(tables.bytes);
    gauges["paxsense_estimator_tables"] = static_cast<double>(tables.tables);
    gauges["paxsense_calibrations_running"] = static_cast<double>(ctx.calibrations_running.load());
    if (ctx.http_threads > 0) gauges["paxsense_http_threads"] = static_cast<double>(ctx.http_threads);
    const std::int64_t cert_end_s = ctx.tls.served().not_after_s;  // 0: plain HTTP
    if (cert_end_s) gauges["paxsense_tls_certificate_expiry_timestamp_seconds"] = static_cast<double>(cert_end_s);
    // Devices (not revoked) whose clock their last upload said was off by a minute or more, or
    // not synchronised: their rides carry wrong times (the dashboard names them). Credentials
    // that run out within two weeks, or have (a car whose token has expired uploads nothing):
    // renewing them is an admin's task, and a fleet issued at once expires at once.
    // Devices' health, for alerts (packaging/prometheus/paxsense-alerts.yml): silent ones (not
    // heard from for --device-silent-after: the agent, its power or its network is down; an
    // agent sends a heartbeat when it has nothing to upload, so a parked car is not silent while
    // it is powered), and of those heard from, the ones whose sensor is not working, the
    // summaries waiting in their spools and those their spools have had to drop.
    const std::int64_t now = utc_now_ms(), soon = now + kExpiringWithinMs;
    double clock_off = 0, clock_unsynced = 0, tokens_expiring = 0, tokens_expired = 0, keys_expiring = 0;
    double silent = 0, never_seen = 0, sensor_faults = 0, spooled = 0, dropped = 0;
    for (const auto& k : ctx.store.api_keys())
      if (!k.revoked_ms && k.expires_ms && *k.expires_ms > now && *k.expires_ms <= soon) ++keys_expiring;
    for (const auto& d : ctx.store.devices()) {
      if (d.revoked_ms) continue;
      if (d.expires_ms && *d.expires_ms <= now) ++tokens_expired;
      else if (d.expires_ms && *d.expires_ms <= soon) ++tokens_expiring;
      if (d.clock_offset_ms && (*d.clock_offset_ms >= 60000 || *d.clock_offset_ms <= -60000)) ++clock_off;
      if (d.clock_synced == false) ++clock_unsynced;
      if (d.expires_ms && *d.expires_ms <= now) continue;  // (counted as expired above)
      if (!d.last_seen_ms) {
        ++never_seen;
        continue;
      }
      if (device_silent(ctx, d, now)) {
        ++silent;
        continue;
      }
      if (sensor_fault(d)) ++sensor_faults;
      spooled += static_cast<double>(d.spool_depth.value_or(0));
      dropped += static_cast<double>(d.drops.value_or(0));
    }
    gauges["paxsense_database_bytes"] = static_cast<double>(ctx.store.database_bytes());
    if (ctx.max_db_bytes > 0) gauges["paxsense_database_max_bytes"] = static_cast<double>(ctx.max_db_bytes);
    gauges["paxsense_devices_clock_off"] = clock_off;
    gauges["paxsense_devices_clock_unsynchronized"] = clock_unsynced;
    gauges["paxsense_device_tokens_expiring"] = tokens_expiring;
    gauges["paxsense_device_tokens_expired"] = tokens_expired;
    gauges["paxsense_api_keys_expiring"] = keys_expiring;
    gauges["paxsense_devices_silent"] = silent;
    gauges["paxsense_devices_never_seen"] = never_seen;
    gauges["paxsense_devices_sensor_fault"] = sensor_faults;
    gauges["paxsense_devices_spooled_summaries"] = spooled;
    gauges["paxsense_devices_dropped_summaries"] = dropped;
    res.body = ctx.metrics.render(gauges);
    res.body += std::string("# HELP paxsense_build_info The server's version.\n# TYPE paxsense_build_info gauge\npaxsense_build_info{version=\"") + kVersion + "\"} 1\n";
    res.body += process_metrics();
    res.body += counter("paxsense_storage_full_total", "Requests refused with 503 because the database could not grow (disk full or --max-db-mb).",
                        ctx.storage_full.load());
    if (ctx.feed) {
      res.body += counter("paxsense_feed_messages_total", "Feed messages handed to websocket connections.", s.messages);
      res.body += counter("paxsense_feed_coalesced_total", "Feed updates replaced by a newer one before a slow client took them.", s.coalesced);
      res.body += counter("paxsense_feed_slow_disconnects_total", "Feed clients disconnected for staying behind.", s.slow_disconnects);
      res.body += counter("paxsense_feed_connects_total", "Websocket feed connections accepted.", s.connects);
    }
    // Estimator tables built and dropped for the cache budget (--estimator-cache-mb): builds that
    // keep rising under steady traffic mean the budget is too small for the fleet's classes.
    res.body += counter("paxsense_estimator_table_builds_total", "Estimator speed tables built (about 1 s each).", tables.builds);
    res.body += counter("paxsense_estimator_table_evictions_total", "Estimator speed tables dropped to stay within the cache budget.",
                        tables.evictions);
    // Certificate reloads (SIGHUP): a failure keeps the old certificate, which then runs out.
    if (cert_end_s) {
      res.body += counter("paxsense_tls_reloads_total", "TLS certificate reloads (SIGHUP) that installed the files' certificate.", ctx.tls.reloads.load());
      res.body += counter("paxsense_tls_reload_failures_total", "TLS certificate reloads refused (the current certificate stays).",
                          ctx.tls.reload_failures.load());
    }
    if (const auto ck = ctx.store.wal_checkpoints()) {
      res.body += counter("paxsense_wal_checkpoints_total", "Checkpoints of the database's write-ahead log.", ck->checkpoints);
      res.body += counter("paxsense_wal_checkpoint_failures_total",
                          "WAL checkpoints that failed (the frames stay in the log; the next one retries).", ck->failures);
    }
    return res;
  });
}

}  // namespace paxsense::server
