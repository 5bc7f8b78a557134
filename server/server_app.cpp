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
  impl_->estimation->set_previous_ride_hints(cfg.previous_ride_hint);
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
