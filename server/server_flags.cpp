#include "server/server_flags.hpp"

#include <iostream>

#include "common/estimate/estimator.hpp"
#include "common/util/flags.hpp"
#include "common/util/version.hpp"

namespace paxsense::server {

std::unique_ptr<ServerConfig> parse_server_flags(int argc, char** argv) {
  ServerConfig d;
  Flags f("paxsense-server [options]",
          "The paxsense fleet server: stores PSD summaries from car agents in SQLite and serves the REST API\n"
          "(/api/v1), /healthz, /metrics and the web pages over HTTPS.");
  f.value("listen", "ADDR:PORT", "address and port to listen on", d.listen)
      .value("db", "FILE", "SQLite database file (created and migrated on start)", d.db_path)
      .value("tls-cert", "FILE", "TLS certificate chain (PEM); SIGHUP reads it and --tls-key again, for new connections")
      .value("tls-key", "FILE", "TLS private key (PEM)")
      .value("self-signed", "DIR", "make (or reuse) a self-signed demo certificate in DIR")
      .toggle("insecure-http", "serve plain HTTP instead of HTTPS (testing only)")
      .value("admin-key-file", "FILE", "admin API key file: read it, or create it with a new key (mode 0600)", d.admin_key_file)
      .value("web-root", "DIR", "directory of the web pages served at / (default: this build's bundled pages, build/web, or installed, PREFIX/share/paxsense/web)")
      .toggle("public-read", "allow reading cars, trains, the feed and GTFS-realtime without a key")
      .toggle("public-feed", "public signage mode: the websocket feed and GTFS-realtime without a key (REST stays keyed)")
      .value("feed-heartbeat", "S", "seconds between feed heartbeats (displays call a feed stale without them)", "10")
      .value("threads", "N",
             "I/O threads (default: 4 x the number of cores). An upload holds one until its commit's fsync, so N bounds the uploads in "
             "flight: set it near the number of agents uploading at once (docs/performance.md)")
      .value("rate-limit-per-address", "R", "requests per second per client address, burst 2R; 0 = off", "1000")
      .value("rate-limit-per-token", "R", "requests per second per API key or device token, burst 2R; 0 = off", "50")
      .value("retention-days", "N",
             "delete raw summaries, and the estimates of interim summaries, older than N days (final summaries' estimates are kept)",
             "90")
      .value("interim-estimate-days", "N",
             "delete the estimates of interim summaries (what signage showed while a car moved, 4-5 a ride and most of the "
             "database) older than N days instead; a car's history keeps one estimate a ride, its final summary's "
             "(default: --retention-days)")
      .toggle("keep-interim-summaries",
              "keep every interim summary (the ride so far, sent while the car moves); by default one is deleted within a "
              "minute of its ride's final summary being stored, which holds the whole ride (its estimate stays until retention)")
      .value("max-db-mb", "MB",
             "largest size the database may grow to; beyond it uploads get 503 storage_full (agents keep them in their spools) "
             "until retention frees room, as on a full disk; 0 = no cap",
             "0")
      .value("device-silent-after", "S",
             "a device not heard from (upload or heartbeat) for S seconds counts as silent in /metrics and on the pages; "
             "agents send a heartbeat every 300 s with nothing to upload",
             "900")
      .value("estimator-cache-mb", "MB",
             "memory for the estimator's precomputed tables, about 69 MB per car class and sensor position (shared by the "
             "class's calibrated cars); tables beyond it are rebuilt when needed (about 1-3 s each)",
             "1024")
      .value("service-accel", "M/S2",
             "the fleet's traction and service braking rate: a ride too short for a cruise spectrum of its own is estimated "
             "from its whole ride, modelled as ramps at this acceleration up to the cruise speed and down again "
             "(docs/accuracy.md: a fleet at 0.8 estimated as at 1.0: such rides' RMSE 6.9 passengers, against 5.1 told 0.8)",
             "1.0")
      .toggle("no-previous-ride-hint",
              "search a ride's first summary from the estimator's fixed loads, not from the load of the car's previous ride "
              "(which places its first scan by default: faster, and nearer where loads change by part at each stop; "
              "further off where they change wholesale, docs/accuracy.md)")
      .value("backup-to", "FILE", "copy the database (--db) to FILE with SQLite's online backup and exit")
      .toggle("version", "print the version and exit")
      .toggle("help", "show this help");
  f.parse(argc, argv);
  if (f.has("help")) {
    std::cout << f.help_text();
    return nullptr;
  }
  if (f.has("version")) {
    std::cout << "paxsense-server " << kVersion << "\n";
    return nullptr;
  }
  if (!f.positional().empty()) throw FlagError("unexpected argument '" + f.positional()[0] + "'");
  auto c = std::make_unique<ServerConfig>();
  c->listen = f.get("listen");
  c->db_path = f.get("db");
  c->tls_cert = f.get("tls-cert");
  c->tls_key = f.get("tls-key");
  c->self_signed_dir = f.get("self-signed");
  c->insecure_http = f.has("insecure-http");
  c->admin_key_file = f.get("admin-key-file");
  c->web_root = f.get("web-root");
  c->public_read = f.has("public-read");
  c->public_feed = f.has("public-feed") || c->public_read;
  c->feed_heartbeat_s = f.number("feed-heartbeat", 10);
  if (c->feed_heartbeat_s < 0.1 || c->feed_heartbeat_s > 3600) throw FlagError("--feed-heartbeat must be 0.1-3600 seconds");
  c->threads = static_cast<int>(f.integer("threads", 0));
  if (c->threads < 0 || c->threads > 256) throw FlagError("--threads must be 0-256");
  c->rate_per_address = f.number("rate-limit-per-address", 1000);
  c->rate_per_token = f.number("rate-limit-per-token", 50);
  if (c->rate_per_address < 0 || c->rate_per_token < 0) throw FlagError("rate limits must be >= 0");
  c->retention_days = static_cast<int>(f.integer("retention-days", 90));
  if (c->retention_days < 1 || c->retention_days > 36500) throw FlagError("--retention-days must be 1-36500");
  const int interim_days = static_cast<int>(f.integer("interim-estimate-days", c->retention_days));
  if (interim_days < 1 || interim_days > 36500) throw FlagError("--interim-estimate-days must be 1-36500");
  c->interim_estimate_days = interim_days;
  c->keep_interim_summaries = f.has("keep-interim-summaries");
  c->previous_ride_hint = !f.has("no-previous-ride-hint");
  c->max_db_mb = f.integer("max-db-mb", 0);
  if (c->max_db_mb < 0 || c->max_db_mb > (std::int64_t{1} << 30)) throw FlagError("--max-db-mb must be 0-1073741824");
  c->device_silent_after_s = f.number("device-silent-after", 900);
  if (!(c->device_silent_after_s >= 1 && c->device_silent_after_s <= 30 * 86400)) throw FlagError("--device-silent-after must be 1-2592000 seconds");
  c->estimator_cache_mb = static_cast<int>(f.integer("estimator-cache-mb", 1024));
  if (c->estimator_cache_mb < 100 || c->estimator_cache_mb > 1 << 20) throw FlagError("--estimator-cache-mb must be 100-1048576");
  c->service_accel_mps2 = f.number("service-accel", 1.0);
  if (const auto problem = estimate::service_accel_problem(c->service_accel_mps2)) throw FlagError("--service-accel " + *problem);
  c->backup_to = f.get("backup-to");
  if (!c->backup_to.empty()) return c;  // a backup needs no listener
  const int modes = (!c->tls_cert.empty() || !c->tls_key.empty()) + !c->self_signed_dir.empty() + c->insecure_http;
  if (modes > 1) throw FlagError("choose one of --tls-cert/--tls-key, --self-signed DIR, --insecure-http");
  if (modes == 0) throw FlagError("HTTPS needs --tls-cert FILE --tls-key FILE (or --self-signed DIR; --insecure-http for plain HTTP)");
  if ((c->tls_cert.empty()) != (c->tls_key.empty())) throw FlagError("--tls-cert and --tls-key go together");
  return c;
}

}  // namespace paxsense::server
