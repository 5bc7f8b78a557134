#pragma once
// Sends spooled summaries to the server in batches: POST /api/v1/summaries with the device
// token, one keep-alive HTTPS connection, the agent's health in headers.
//
// Outcomes of one attempt (upload_once):
//   200           the acknowledged seqs (stored or duplicate) leave the spool;
//   400/404/413/415/422 (the server will never take it): the batch is retried one summary at a
//                 time to find the culprit, which is quarantined with the server's reason;
//   401/403       credentials refused: retried with backoff (fix the token), nothing dropped;
//   408/429/5xx, transport errors: retried after backoff, honouring Retry-After.
// The server deduplicates by (device, seq), so a retry after a lost response never
// double-counts.
// A token from a token file is read again before a request when the file has changed (a new
// token for the same device: POST /api/v1/devices/{id}/token); an unreadable or empty file
// keeps the token in use.
// Heartbeats: with nothing to upload for cfg.heartbeat_s (the first 15 s after the start),
// upload_once sends POST /api/v1/heartbeat with the same health headers and no body. 200 and a
// successful upload restart the period; 404/405 (a server without the endpoint) turn heartbeats
// off for this run; other failures are retried like uploads.
// Not thread-safe; used by the agent's upload loop only.

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include <functional>

#include "agent/config.hpp"
#include "agent/health.hpp"
#include "agent/spool.hpp"

namespace paxsense::net {
class HttpClient;
}

namespace paxsense::agent {

struct UploadResult {
  enum class Kind { kNothing, kSent, kRetry } kind = Kind::kNothing;
  std::size_t acknowledged = 0;
  std::size_t quarantined = 0;
  double retry_after_s = 0;  // > 0 when the server asked for a delay
  std::string message;
};

class Uploader {
 public:
  Uploader(const AgentConfig& cfg, Spool& spool, std::string agent_version);
  ~Uploader();
  UploadResult upload_once();
  // Where the sensor's part of the health headers comes from (called once per batch).
  void set_health(std::function<Health()> f) { health_ = std::move(f); }

 private:
  AgentConfig cfg_;
  Spool& spool_;
  std::string version_;
  std::unique_ptr<net::HttpClient> client_;
  std::map<std::string, std::string> health_headers() const;  // the credential, the agent's health and clock
  UploadResult heartbeat();
  // cfg_.token from cfg_.token_file again when the file has changed (its time or size): an admin
  // gave the device a new token (POST /api/v1/devices/{id}/token), the device id stays.
  void reread_token_file();
  std::filesystem::file_time_type token_mtime_{};
  std::uintmax_t token_size_ = 0;
  bool token_file_unusable_ = false;
  double next_heartbeat_s_ = 0;  // monotonic time of the next heartbeat, while nothing is pending
  bool heartbeat_unsupported_ = false;
  std::size_t isolate_left_ = 0;  // records of a refused batch still to send one at a time
  double started_s_;
  std::function<Health()> health_;
};

}  // namespace paxsense::agent
