#include "server/server_app.hpp"

#include <sys/stat.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>

#include "common/estimate/estimator.hpp"
#include "common/estimate/speed_table.hpp"
#include "common/net/tls.hpp"
#include "common/util/flags.hpp"
#include "common/util/log_line.hpp"
#include "common/util/time.hpp"
#include "common/util/version.hpp"
#include "server/api/api.hpp"
#include "server/feed/feed_hub.hpp"
#include "server/http/http_server.hpp"
#include "server/http/router.hpp"
#include "server/metrics.hpp"
#include "server/rate_limiter.hpp"
#include "server/store/store.hpp"

#include <algorithm>
#include <condition_variable>
#include <functional>
#include <vector>
#include <thread>

namespace paxsense::server {

namespace fs = std::filesystem;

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

namespace {

void split_listen(const std::string& s, std::string* addr, unsigned short* port) {
  const auto colon = s.rfind(':');
  if (colon == std::string::npos || colon == 0) throw std::runtime_error("--listen must be ADDR:PORT, got '" + s + "'");
  *addr = s.substr(0, colon);
  if (addr->size() > 2 && addr->front() == '[' && addr->back() == ']') *addr = addr->substr(1, addr->size() - 2);
  const std::string p = s.substr(colon + 1);
  if (p.empty() || p.size() > 5 || p.find_first_not_of("0123456789") != std::string::npos || std::stol(p) > 65535)
    throw std::runtime_error("--listen port must be 0-65535, got '" + p + "'");
  *port = static_cast<unsigned short>(std::stol(p));
}

void ensure_parent(const std::string& file) {
  const fs::path parent = fs::path(file).parent_path();
  std::error_code ec;
  if (!parent.empty()) fs::create_directories(parent, ec);
  if (ec) throw std::runtime_error("cannot create directory '" + parent.string() + "': " + ec.message());
}

// Reads the admin key file, or creates it with a new key. A key read from a file that the
// database does not know (a fresh database) is registered, so the file stays the way in.
void provision_admin_key(Store& store, const std::string& file) {
  std::ifstream in(file);
  if (in) {
    std::string key;
    std::getline(in, key);
    while (!key.empty() && (key.back() == '\r' || key.back() == ' ')) key.pop_back();
    if (key.rfind("pxk_", 0) != 0 || key.size() < 20) throw std::runtime_error("admin key file '" + file + "' does not hold a paxsense key");
    if (!store.api_key(key)) throw std::runtime_error("admin key in '" + file + "' is not known to this database; move the file away to create a new one");
    return;
  }
  ensure_parent(file);
  const std::string key = store.create_api_key(Role::kAdmin, "initial admin key");
  const std::string tmp = file + ".tmp";
  {
    const mode_t old = umask(077);
    std::ofstream out(tmp, std::ios::trunc);
    umask(old);
    if (!out) throw std::runtime_error("cannot write admin key file '" + file + "'");
    out << key << "\n";
    out.flush();
    if (!out) throw std::runtime_error("cannot write admin key file '" + file + "'");
  }
  chmod(tmp.c_str(), 0600);
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) throw std::runtime_error("cannot write admin key file '" + file + "': " + ec.message());
  LogLine() << "paxsense-server: created admin key file " << file << " (mode 0600)";
}

}  // namespace

void backup_database(const std::string& db_path, const std::string& out_path) {
  if (!fs::is_regular_file(db_path)) throw std::runtime_error("no database '" + db_path + "'");
  if (fs::exists(out_path)) throw std::runtime_error("'" + out_path + "' exists; refusing to overwrite it");
  Store::backup(db_path, out_path);
}

struct ServerApp::Impl {
  std::unique_ptr<Store> store;
  std::unique_ptr<RateLimiter> per_address, per_token;
  // Periodic work beside the server (retention, feed ticks), each on its own thread.
  std::vector<std::thread> background;
  std::mutex stop_mu;
  std::condition_variable stop_cv;
  bool stopping = false;

  // Runs fn every `period` (first at once when `now`) until stop_background().
  void every(std::chrono::milliseconds period, bool now, std::function<void()> fn) {
    background.emplace_back([this, period, now, fn = std::move(fn)] {
      std::unique_lock l(stop_mu);
      for (bool first = now; first || !stop_cv.wait_for(l, period, [this] { return stopping; }); first = false) {
        l.unlock();
        fn();
        l.lock();
      }
    });
  }
  void stop_background() {
    {
      std::lock_guard l(stop_mu);
      stopping = true;
    }
    stop_cv.notify_all();
    for (auto& t : background)
      if (t.joinable()) t.join();
    background.clear();
  }
  std::int64_t retention_ms = 0, interim_estimate_ms = 0;
  bool keep_interim_summaries = false;
  Metrics metrics;
  Router router;
  std::unique_ptr<EstimationService> estimation;
  std::unique_ptr<ApiContext> ctx;
  std::unique_ptr<FeedHub> feed;
  double tick_s = 1;
  std::unique_ptr<HttpServer> http;
  std::string cert_file;  // empty: plain HTTP

  // A certificate now served (ctx->tls, for /metrics and the daily warning: not the file, which
  // may be newer), and its line in the log.
  void note_certificate(const char* what, const tls::CertificateInfo& info) {
    ctx->tls.set_served(info);
    const std::int64_t now_s = utc_now_ms() / 1000;
    LogLine() << "paxsense-server: " << what << " " << cert_file << ": " << describe_certificate(info, now_s);
    if (const auto w = expiry_warning(info, now_s); !w.empty()) LogLine() << "paxsense-server: " << w;
  }
};

ServerApp::ServerApp(const ServerConfig& cfg) : impl_(std::make_unique<Impl>()) {
  HttpServerOptions h;
  split_listen(cfg.listen, &h.address, &h.port);
  // Request handlers block: an upload waits for its group commit's fsync. More threads than
  // cores keep the CPU busy meanwhile and let concurrent uploads share the next commit
  // (ingest_bench: 8 threads on 2 cores carry 10-25 % more than 2). Idle threads cost as well:
  // with 8 agents, 32 threads carried about 10 % less than 8; with 32 agents, 32 threads about
  // 17 % more (docs/performance.md, 2026-12-22).
  h.threads = cfg.threads > 0 ? cfg.threads : 4 * static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  h.tls = !cfg.insecure_http;
  if (!cfg.self_signed_dir.empty()) {
    const auto p = tls::ensure_self_signed(cfg.self_signed_dir);
    h.cert_file = p.cert_file;
    h.key_file = p.key_file;
  } else {
    h.cert_file = cfg.tls_cert;
    h.key_file = cfg.tls_key;
  }
  if (h.tls) {
    for (const auto& f : {h.cert_file, h.key_file})
      if (!fs::is_regular_file(f)) throw std::runtime_error("TLS file '" + f + "' does not exist");
  }
  if (cfg.db_path != ":memory:") ensure_parent(cfg.db_path);
  try {
    impl_->store = std::make_unique<Store>(cfg.db_path);
  } catch (const db::SqliteError& e) {
    throw std::runtime_error(e.what());
  }
  provision_admin_key(*impl_->store, cfg.admin_key_file);

  ApiOptions api;
  api.public_read = cfg.public_read;
  api.public_feed = cfg.public_feed;
  api.web_root = cfg.web_root;
  if (api.web_root.empty()) {
    // The bundled pages of this build (build/web), else the installed ones (PREFIX/share/
    // paxsense/web beside PREFIX/bin: cmake/packaging.cmake), else ./web.
    std::error_code ec;
    const fs::path prefix = fs::read_symlink("/proc/self/exe", ec).parent_path().parent_path();
    if (!ec && fs::is_regular_file(prefix / "web" / ".bundled")) api.web_root = (prefix / "web").string();
    else if (!ec && fs::is_regular_file(prefix / "share" / "paxsense" / "web" / "index.html")) api.web_root = (prefix / "share" / "paxsense" / "web").string();
    else if (fs::is_directory("web")) api.web_root = "web";
  }
  if (!api.web_root.empty() && !fs::is_directory(api.web_root)) throw std::runtime_error("--web-root '" + api.web_root + "' is not a directory");
  estimate::EstimatorOptions estimator_options;
  estimator_options.ramp_accel_mps2 = cfg.service_accel_mps2;
  impl_->estimation = std::make_unique<EstimationService>(*impl_->store, impl_->metrics, estimator_options);
  impl_->ctx = std::make_unique<ApiContext>(*impl_->store, impl_->metrics, api, *impl_->estimation);
  impl_->ctx->device_silent_after_ms = static_cast<std::int64_t>(cfg.device_silent_after_s * 1000.0);
  impl_->ctx->http_threads = h.threads;
  if (cfg.max_db_mb > 0) {
    impl_->ctx->max_db_bytes = impl_->store->set_max_bytes(cfg.max_db_mb << 20);
    LogLine() << "paxsense-server: database capped at " << (impl_->ctx->max_db_bytes >> 20) << " MiB (--max-db-mb; "
              << (impl_->store->database_bytes() >> 20) << " MiB in use)";
  }
  FeedOptions fo;
  fo.heartbeat_s = cfg.feed_heartbeat_s;
  impl_->feed = std::make_unique<FeedHub>(*impl_->ctx, fo);
  impl_->ctx->feed = impl_->feed.get();
  impl_->tick_s = std::clamp(cfg.feed_heartbeat_s / 2, 0.05, 1.0);
  add_all_routes(impl_->router, *impl_->ctx);

  impl_->per_address = std::make_unique<RateLimiter>(cfg.rate_per_address, 2 * cfg.rate_per_address);
  impl_->per_token = std::make_unique<RateLimiter>(cfg.rate_per_token, 2 * cfg.rate_per_token);
  impl_->retention_ms = static_cast<std::int64_t>(cfg.retention_days) * 86400000LL;
  impl_->interim_estimate_ms = static_cast<std::int64_t>(cfg.interim_estimate_days.value_or(cfg.retention_days)) * 86400000LL;
  impl_->keep_interim_summaries = cfg.keep_interim_summaries;
  estimate::set_speed_table_budget(static_cast<std::size_t>(cfg.estimator_cache_mb) << 20);
  Impl* m = impl_.get();
  auto limited = [m](Request& req) -> std::optional<Response> {
    double wait = m->per_address->take(req.remote_address);
    const std::string auth = req.header("authorization");
    if (wait == 0 && !auth.empty()) wait = m->per_token->take(std::to_string(std::hash<std::string>{}(auth)));
    if (wait == 0) return std::nullopt;
    req.route = "(rate-limited)";
    Response r = error_response(429, "rate_limited", "too many requests; retry later");
    r.headers["Retry-After"] = std::to_string(static_cast<long>(std::ceil(wait)));
    return r;
  };
  impl_->http = std::make_unique<HttpServer>(
      h, [m, limited](Request& req) {
        if (auto r = limited(req)) return *r;
        return m->router.dispatch(req);
      },
      [m](const std::string& method, const std::string& path) { return m->router.body_limit(method, path); },
      [m](const Request& req, const Response& res, double secs) {
        m->metrics.record_request(req.route, req.method, res.status, secs);
        // One key=value line per request; never the Authorization header, a query or a body. who=
        // is the key or device id the request authenticated as (an audit trail of admin changes).
        // Built as one string and written in one call (log_line): concurrent requests' lines stay
        // whole. The client's values are percent-encoded where they would break the line or a field.
        std::string line;
        line.reserve(96 + req.path.size() + req.route.size());
        line.append("ts=").append(format_iso8601_ms(utc_now_ms())).append(" remote=").append(log_value(req.remote_address));
        line.append(" method=").append(log_value(req.method)).append(" path=").append(log_value(req.path));
        line.append(" route=").append(log_value(req.route));
        line.append(" status=").append(std::to_string(res.status)).append(" bytes=").append(std::to_string(res.body.size()));
        line.append(" us=").append(std::to_string(static_cast<long>(secs * 1e6)));
        line.append(" who=").append(req.principal.empty() ? std::string("-") : log_value(req.principal));
        log_line(line);
      },
      [m, limited](Request& req) {
        UpgradeDecision d;
        if (auto r = limited(req)) return d.refuse = *r, d;
        if (req.path != "/api/v1/feed") return d.refuse = error_response(404, "not_found", "no websocket at " + req.path), d;
        req.route = "/api/v1/feed";
        return m->feed->upgrade(req);
      });
  LogLine() << "paxsense-server: version " << kVersion << ", listening on " << (h.tls ? "https" : "http") << "://" << h.address << ":" << port()
            << " (database " << cfg.db_path << ", schema v" << impl_->store->schema_version() << ")";
  if (h.tls) {
    impl_->cert_file = h.cert_file;
    impl_->note_certificate("TLS certificate", tls::certificate_info(h.cert_file));
  }
}

bool ServerApp::reload_tls() {
  Impl* m = impl_.get();
  try {
    m->http->reload_tls();
  } catch (const std::exception& e) {
    ++m->ctx->tls.reload_failures;
    LogLine() << "paxsense-server: TLS reload failed, the current certificate stays: " << e.what();
    return false;
  }
  ++m->ctx->tls.reloads;
  try {
    m->note_certificate("TLS certificate reloaded from", tls::certificate_info(m->cert_file));
  } catch (const std::exception& e) {  // the file changed again since it was loaded
    LogLine() << "paxsense-server: TLS certificate reloaded from " << m->cert_file << "; cannot describe it: " << e.what();
  }
  return true;
}

bool ServerApp::responsive(double timeout_s) { return impl_->http->responsive(timeout_s); }

std::string ServerApp::status_line() {
  const auto clients = impl_->feed->stats().clients;
  return "serving; " + std::to_string(clients) + " feed client" + (clients == 1 ? "" : "s") + ", " +
         std::to_string(impl_->store->summary_count()) + " summaries stored";
}

ServerApp::~ServerApp() { impl_->stop_background(); }
unsigned short ServerApp::port() const { return impl_->http->port(); }
void ServerApp::run() {
  Impl* m = impl_.get();
  const std::int64_t keep_ms = m->retention_ms, keep_interim_ms = m->interim_estimate_ms;
  // Retention: delete raw summaries and interim summaries' estimates past their ages
  // (--retention-days, --interim-estimate-days), at start and every 10 minutes.
  m->every(std::chrono::minutes(10), true, [m, keep_ms, keep_interim_ms] {
    try {
      const std::int64_t now = utc_now_ms();
      const auto n = m->store->delete_summaries_received_before(now - keep_ms);
      const auto ne = m->store->delete_interim_estimates_computed_before(now - keep_interim_ms);
      if (n > 0 || ne > 0)
        LogLine() << "paxsense-server: retention deleted " << n << " summaries and " << ne << " estimates of interim summaries";
    } catch (const std::exception& e) {
      LogLine() << "paxsense-server: retention failed: " << e.what();
    }
  });
  // Interim summaries whose ride's final summary is stored, deleted every minute (the first pass
  // at start takes those a stop left).
  if (!m->keep_interim_summaries)
    m->every(std::chrono::minutes(1), true, [m] {
      try {
        m->metrics.add_interims_deleted(m->store->delete_superseded_interims());
      } catch (const std::exception& e) {
        LogLine() << "paxsense-server: deleting superseded interim summaries failed: " << e.what();
      }
    });
  // Failed WAL checkpoints (the data stays in the log; a full disk or an I/O error shows here),
  // once a minute.
  m->every(std::chrono::minutes(1), false, [m, seen = std::make_shared<std::int64_t>(0)] {
    const auto ck = m->store->wal_checkpoints();
    if (ck && ck->failures > *seen) {
      LogLine() << "paxsense-server: " << ck->failures - *seen << " WAL checkpoint(s) failed in the last minute; last: " << ck->last_error;
      *seen = ck->failures;
    }
  });
  // The estimator tables the stored fleet will need, built once at start beside the first
  // requests (EstimationService::warm_up), so that a restart does not stall the first uploads.
  m->every(std::chrono::hours(24 * 365), true, [m] {
    const auto t0 = std::chrono::steady_clock::now();
    const auto before = estimate::speed_table_cache_stats();
    const std::size_t cars = m->estimation->warm_up([m] {
      std::lock_guard l(m->stop_mu);
      return m->stopping;
    });
    if (cars == 0) return;
    const auto after = estimate::speed_table_cache_stats();
    char secs[32];
    std::snprintf(secs, sizeof secs, "%.1f", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    LogLine() << "paxsense-server: estimator tables warmed from " << cars << " stored car" << (cars == 1 ? "" : "s")
              << " (one per class, calibration and sensor position): " << after.builds - before.builds << " built, "
              << (after.bytes >> 20) << " MiB held, in " << secs << " s";
  });
  // A certificate near its end (or past it) warned of once a day, beside the warning at start
  // and at each reload.
  if (!m->cert_file.empty())
    m->every(std::chrono::hours(24), false, [m] {
      if (const auto w = expiry_warning(m->ctx->tls.served(), utc_now_ms() / 1000); !w.empty()) LogLine() << "paxsense-server: " << w;
    });
  // Feed heartbeats and slow-client checks, once a second (or at half the heartbeat period).
  m->every(std::chrono::milliseconds(static_cast<long>(m->tick_s * 1000)), false, [m] { m->feed->tick(); });
  m->http->run();
  m->stop_background();
}
void ServerApp::stop() { impl_->http->stop(); }

}  // namespace paxsense::server
