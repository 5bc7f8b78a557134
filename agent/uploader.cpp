#include "agent/uploader.hpp"

#include <algorithm>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "agent/health.hpp"
#include "common/net/http_client.hpp"
#include "common/summary/codec.hpp"
#include "common/util/log_line.hpp"
#include "common/util/time.hpp"

namespace paxsense::agent {

Uploader::Uploader(const AgentConfig& cfg, Spool& spool, std::string agent_version)
    : cfg_(cfg), spool_(spool), version_(std::move(agent_version)), started_s_(monotonic_s()) {
  // The first heartbeat soon after the start (when there is nothing to upload by then), so that
  // the server learns of a restart and of the sensor's state without waiting a whole period.
  next_heartbeat_s_ = started_s_ + std::min(cfg.heartbeat_s, 15.0);
  net::HttpClientOptions o;
  o.base_url = cfg.server_url;
  o.ca_file = cfg.ca_file;
  o.verify = cfg.tls_verify;
  o.pin_sha256 = cfg.server_key_sha256;
  o.connect_timeout_s = 10;
  o.request_timeout_s = 30;
  o.user_agent = "paxsense-agent/" + version_;
  client_ = std::make_unique<net::HttpClient>(o);
}

Uploader::~Uploader() = default;

void Uploader::reread_token_file() {
  if (cfg_.token_file.empty()) return;
  std::error_code ec;
  const auto mtime = std::filesystem::last_write_time(cfg_.token_file, ec);
  const auto size = ec ? 0 : std::filesystem::file_size(cfg_.token_file, ec);
  if (!ec && mtime == token_mtime_ && size == token_size_) return;
  const std::string token = ec ? std::string() : read_token_file(cfg_.token_file).value_or("");
  if (token.empty()) {  // gone, unreadable or empty: most likely being rewritten; keep the one in use
    if (!token_file_unusable_) LogLine() << "paxsense-agent: token file " << cfg_.token_file << " cannot be read or is empty; keeping the token in use";
    token_file_unusable_ = true;
    return;
  }
  token_file_unusable_ = false;
  token_mtime_ = mtime, token_size_ = size;
  if (token == cfg_.token) return;
  cfg_.token = token;
  LogLine() << "paxsense-agent: token file " << cfg_.token_file << " has a new token; using it from now on";
}

std::map<std::string, std::string> Uploader::health_headers() const {
  std::map<std::string, std::string> headers{
      {"Authorization", "Bearer " + cfg_.token},
      {"X-Paxsense-Agent-Version", version_},
      {"X-Paxsense-Spool-Depth", std::to_string(spool_.depth())},
      {"X-Paxsense-Drops", std::to_string(spool_.drops())},
      {"X-Paxsense-Uptime-S", std::to_string(static_cast<long>(monotonic_s() - started_s_))},
      // The agent's wall clock as the request leaves, which its rides are timed by: the server
      // compares it with its own (a Pi's clock before NTP can be hours off).
      {"X-Paxsense-Clock-Ms", std::to_string(utc_now_ms())},
  };
  if (const auto synced = wall_clock_synchronized()) headers["X-Paxsense-Clock-Synced"] = *synced ? "1" : "0";
  if (health_) {
    const Health h = health_();
    headers["X-Paxsense-Sensor"] = h.sensor_status.substr(0, 120);
    headers["X-Paxsense-Dropped-Samples"] = std::to_string(h.dropped_samples);
    if (h.cpu_temp_c) {
      char t[16];
      std::snprintf(t, sizeof t, "%.1f", *h.cpu_temp_c);
      headers["X-Paxsense-Cpu-Temp-C"] = t;
    }
  }
  return headers;
}

UploadResult Uploader::heartbeat() {
  UploadResult r;
  net::HttpResponse res;
  try {
    res = client_->request("POST", "/api/v1/heartbeat", "", "application/octet-stream", health_headers());
  } catch (const net::HttpError& e) {
    r.kind = UploadResult::Kind::kRetry;
    r.message = std::string("heartbeat: ") + e.what();
    return r;
  }
  if (res.status == 200) {
    next_heartbeat_s_ = monotonic_s() + cfg_.heartbeat_s;
    r.kind = UploadResult::Kind::kSent;
    return r;
  }
  if (res.status == 404 || res.status == 405) {
    // A server from before heartbeats: uploads go on as before, and the car counts as silent
    // there while it has nothing to upload.
    heartbeat_unsupported_ = true;
    r.kind = UploadResult::Kind::kSent;
    r.message = "the server has no heartbeat endpoint (HTTP " + std::to_string(res.status) + "); heartbeats off until the agent restarts";
    return r;
  }
  r.kind = UploadResult::Kind::kRetry;
  r.message = "heartbeat: HTTP " + std::to_string(res.status) + ": " + res.body.substr(0, 300);
  const std::string ra = res.header("retry-after");
  if (!ra.empty() && ra.size() < 8 && ra.find_first_not_of("0123456789") == std::string::npos) r.retry_after_s = std::stod(ra);
  return r;
}

UploadResult Uploader::upload_once() {
  reread_token_file();
  UploadResult r;
  const auto recs = spool_.peek(isolate_left_ > 0 ? 1 : static_cast<std::size_t>(cfg_.batch_size));
  if (recs.empty()) {
    isolate_left_ = 0;
    if (cfg_.heartbeat_s > 0 && !heartbeat_unsupported_ && monotonic_s() >= next_heartbeat_s_) return heartbeat();
    return r;
  }
  std::string body;
  for (const auto& rec : recs) body.append(reinterpret_cast<const char*>(rec.wire.data()), rec.wire.size());
  const auto headers = health_headers();
  net::HttpResponse res;
  try {
    res = client_->request("POST", "/api/v1/summaries", body, kSummaryContentType, headers);
  } catch (const net::HttpError& e) {
    r.kind = UploadResult::Kind::kRetry;
    r.message = e.what();
    return r;
  }
  if (res.status == 200) {
    std::vector<std::uint64_t> acked;
    try {
      auto j = nlohmann::json::parse(res.body);
      for (const auto& x : j.at("results")) acked.push_back(x.at("seq").get<std::uint64_t>());
    } catch (const std::exception&) {
      for (const auto& rec : recs) acked.push_back(rec.seq);  // 200 means the batch committed
    }
    spool_.remove(acked);
    next_heartbeat_s_ = monotonic_s() + cfg_.heartbeat_s;
    r.kind = UploadResult::Kind::kSent;
    r.acknowledged = acked.size();
    // While isolating, send the rest of the refused batch one at a time.
    if (isolate_left_ > 0) --isolate_left_;
    return r;
  }
  const std::string reason = "HTTP " + std::to_string(res.status) + ": " + res.body.substr(0, 300);
  const bool permanent = res.status == 400 || res.status == 404 || res.status == 413 || res.status == 415 || res.status == 422;
  if (permanent) {
    if (recs.size() > 1) {
      isolate_left_ = recs.size();
      r.kind = UploadResult::Kind::kSent;  // try again at once, one at a time
      r.message = reason + " (isolating the refused summary)";
      return r;
    }
    spool_.quarantine(recs[0].seq, reason);
    if (isolate_left_ > 0) --isolate_left_;
    r.kind = UploadResult::Kind::kSent;
    r.quarantined = 1;
    r.message = "quarantined seq " + std::to_string(recs[0].seq) + ": " + reason;
    return r;
  }
  r.kind = UploadResult::Kind::kRetry;
  r.message = reason;
  const std::string ra = res.header("retry-after");
  if (!ra.empty() && ra.size() < 8 && ra.find_first_not_of("0123456789") == std::string::npos) r.retry_after_s = std::stod(ra);
  return r;
}

}  // namespace paxsense::agent
