#pragma once
// paxsense-server's configuration: the settings with their defaults, and argv parsed into them
// (the flags, their help text and their checks).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace paxsense::server {

struct ServerConfig {
  std::string listen = "127.0.0.1:8443";
  std::string db_path = "var/paxsense.db";
  std::string tls_cert, tls_key;
  std::string self_signed_dir;     // make/reuse a demo pair here
  bool insecure_http = false;
  std::string admin_key_file = "var/admin.key";
  std::string web_root;            // empty: ./web if it exists
  bool public_read = false;
  bool public_feed = false;        // websocket feed and GTFS-realtime without a key
  double feed_heartbeat_s = 10;
  int threads = 0;
  double rate_per_address = 1000;  // requests/s per client address (burst 2×); 0 = off
  double rate_per_token = 50;      // requests/s per credential (burst 2×); 0 = off
  int retention_days = 90;         // raw summaries older than this are deleted
  // Interim summaries' estimates (what signage showed while a car moved; 4–5 a ride, most of the
  // database: docs/performance.md, growth) older than this are deleted; final summaries' are kept.
  std::optional<int> interim_estimate_days;  // --interim-estimate-days; nullopt: retention_days
  bool keep_interim_summaries = false;  // else an interim summary is deleted once its ride's final summary is stored
  int estimator_cache_mb = 1024;   // estimator speed tables kept (~69 MB per car class and sensor position)
  std::int64_t max_db_mb = 0;      // cap on the database's size (0: none); beyond it writes fail as on a full disk
  double device_silent_after_s = 900;  // a device not heard from for this long is "silent" (/metrics, the pages)
  double service_accel_mps2 = 1.0;     // the fleet's traction and braking rate: the ramps of a whole ride's spectrum
  bool previous_ride_hint = true;      // a ride's first summary searched from the previous ride's load (EstimationService)
  std::string backup_to;           // when set: copy the database there online and exit
};

// Parses argv; prints help and returns nullptr for --help (the version for --version). Throws FlagError / std::runtime_error
// (one-line reasons) on bad flags.
std::unique_ptr<ServerConfig> parse_server_flags(int argc, char** argv);

}  // namespace paxsense::server
