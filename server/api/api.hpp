#pragma once
// The REST API under /api/v1, the operational endpoints and the web pages, on one Router.
// Each add_*_routes() lives in its own file; they share an ApiContext.

#include <atomic>
#include <cstdint>
#include <exception>
#include <optional>
#include <string>

#include "server/estimation.hpp"
#include "server/http/router.hpp"
#include "server/metrics.hpp"
#include "server/store/store.hpp"
#include "server/tls_status.hpp"

namespace paxsense::server {

class FeedHub;

struct ApiOptions {
  bool public_read = false;  // GET endpoints (cars, trains) without a key, for public signage
  bool public_feed = false;  // the websocket feed and GTFS-realtime without a key (implied by public_read)
  std::string web_root;      // directory served at /; empty: no web pages
};

struct ApiContext {
  Store& store;
  Metrics& metrics;
  ApiOptions options;
  EstimationService& estimation;
  FeedHub* feed = nullptr;  // live feed to notify of changes; null when none runs
  // Calibration fits in progress (POST /api/v1/cars/{id}/calibration runs one at a time).
  std::atomic<int> calibrations_running{0};
  // The served certificate's validity and reloads, for /metrics.
  TlsStatus tls{};
  // Requests refused because the database could not grow (a full disk, or --max-db-mb), and when
  // the log last said so.
  std::atomic<std::uint64_t> storage_full{0};
  std::atomic<std::int64_t> storage_full_logged_ms{0};
  std::int64_t max_db_bytes = 0;  // the cap in force (0: none)
  // A device not heard from (an upload or a heartbeat) for this long is silent: its agent, its
  // power or its network is down (the agent's heartbeat keeps a quiet car from counting).
  std::int64_t device_silent_after_ms = 15 * 60000;
  // The server's I/O threads (--threads), for /metrics: an upload holds one until its commit, so
  // the uploads' time in flight against this count says when to raise it.
  int http_threads = 0;
};

void add_car_routes(Router& r, ApiContext& ctx);
void add_train_routes(Router& r, ApiContext& ctx);
void add_summary_routes(Router& r, ApiContext& ctx);
void add_ops_routes(Router& r, ApiContext& ctx);
void add_static_routes(Router& r, ApiContext& ctx);
void add_fleet_routes(Router& r, ApiContext& ctx);
void add_feed_routes(Router& r, ApiContext& ctx);
void add_gtfs_routes(Router& r, ApiContext& ctx);
void add_fit_routes(Router& r, ApiContext& ctx);

// All of the above, and the error mapper below.
void add_all_routes(Router& r, ApiContext& ctx);
// A handler's database error as the client's answer: SQLITE_FULL → 503 storage_full with
// Retry-After 60 (counted, logged once a minute), SQLITE_BUSY/LOCKED → 503 busy with
// Retry-After 1; anything else nullopt (the router's 500).
std::optional<Response> storage_error_response(ApiContext& ctx, const Request& req, const std::exception& e);

// Shared helpers for handlers.
// nullopt when the caller may read; otherwise the refusal to return.
std::optional<Response> require_reader(ApiContext& ctx, const Request& req);
std::optional<Response> require_admin(ApiContext& ctx, const Request& req);
// Like require_reader, but public_feed also lets a caller without a key in.
std::optional<Response> require_feed_reader(ApiContext& ctx, const Request& req);
// Parses a JSON object body; sets *err to a 400/415 response on failure.
bool parse_json_body(const Request& req, nlohmann::json* out, Response* err);
// Optional expiry of a new credential: "expires" (ISO 8601, in the future) or "expires_in_days"
// (0 < d ≤ 3650) in a JSON object; neither: never expires. False with *err (400) when malformed.
bool parse_expiry(const nlohmann::json& j, std::optional<std::int64_t>* out, Response* err);

}  // namespace paxsense::server
