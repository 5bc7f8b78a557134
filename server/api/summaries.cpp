// What devices send: POST /api/v1/summaries, a batch of wire-format summaries from one device,
// and POST /api/v1/heartbeat, the device's health alone while it has nothing to upload (a parked
// train, a failed sensor), so that the server can tell a quiet car from a silent one.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <span>

#include "common/summary/codec.hpp"
#include "common/util/time.hpp"
#include "server/api/api.hpp"
#include "server/auth/auth.hpp"
#include "server/feed/feed_hub.hpp"

namespace paxsense::server {

using nlohmann::json;

namespace {
constexpr std::size_t kMaxBatch = 500;

std::int64_t header_int(const Request& req, const char* name) {
  const std::string v = req.header(name);
  if (v.empty() || v.size() > 18 || v.find_first_not_of("0123456789") != std::string::npos) return -1;
  return std::stoll(v);
}

// The agent's health headers (agent/uploader.cpp), on uploads and heartbeats alike.
DeviceHealth health_from_headers(const Request& req) {
  DeviceHealth h;
  h.agent_version = req.header("x-paxsense-agent-version").substr(0, 64);
  h.spool_depth = header_int(req, "x-paxsense-spool-depth");
  h.drops = header_int(req, "x-paxsense-drops");
  h.uptime_s = header_int(req, "x-paxsense-uptime-s");
  h.dropped_samples = header_int(req, "x-paxsense-dropped-samples");
  h.sensor_status = req.header("x-paxsense-sensor").substr(0, 120);
  // The device's clock against ours as the request arrived (the request's own travel, a few
  // ms, included): the rides it uploads are timed by that clock.
  if (const std::int64_t clock = header_int(req, "x-paxsense-clock-ms"); clock > 0) h.clock_offset_ms = clock - utc_now_ms();
  if (const std::string v = req.header("x-paxsense-clock-synced"); v == "1" || v == "0") h.clock_synced = v == "1";
  if (const std::string t = req.header("x-paxsense-cpu-temp-c"); !t.empty() && t.size() < 12) {
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    if (end == t.c_str() + t.size() && v > -60 && v < 200) h.cpu_temp_c = v;
  }
  return h;
}
// The upload's answer, {"duplicates":D,"results":[{"seq":S,"status":"stored"|"duplicate"},…],
// "stored":N}, written directly: as nlohmann::json would write it (keys in order, no spaces),
// without building the document first (about 2 % of the server's CPU under ingest_bench).
Response upload_response(std::int64_t stored, std::int64_t dup, const std::vector<PsdSummary>& batch, const std::vector<IngestResult>& results) {
  Response r;
  r.status = 200;
  std::string& b = r.body;
  b.reserve(48 + 40 * batch.size());
  b += "{\"duplicates\":";
  b += std::to_string(dup);
  b += ",\"results\":[";
  for (std::size_t i = 0; i < batch.size(); ++i) {
    b += i ? ",{\"seq\":" : "{\"seq\":";
    b += std::to_string(batch[i].seq);
    b += results[i] == IngestResult::kStored ? ",\"status\":\"stored\"}" : ",\"status\":\"duplicate\"}";
  }
  b += "],\"stored\":";
  b += std::to_string(stored);
  b += '}';
  return r;
}
}  // namespace

void add_summary_routes(Router& r, ApiContext& ctx) {
  r.add("POST", "/api/v1/summaries", [&ctx](Request& req) {
    // The upload's lookups (its token, its car, the seqs it stored already, the car's latest
    // estimate) in one read transaction, ended before the write.
    Store::ReadScope reads(ctx.store);
    const Principal p = authenticate(ctx.store, req);
    if (p.kind == Principal::Kind::kNone) return unauthorized(p);
    if (p.kind != Principal::Kind::kDevice) return forbidden("only device tokens upload summaries");
    if (req.header("content-type").rfind(kSummaryContentType, 0) != 0)
      return error_response(415, "unsupported_media_type", std::string("send Content-Type: ") + kSummaryContentType);
    if (req.body.empty()) return error_response(400, "bad_summary", "empty batch");
    std::vector<PsdSummary> batch;
    try {
      batch = decode_batch(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(req.body.data()), req.body.size()), kMaxBatch);
    } catch (const SummaryDecodeError& e) {
      ctx.metrics.add_ingested(0, 0, 1);
      return error_response(400, std::string("bad_summary.") + to_string(e.code()), e.what());
    }
    std::vector<std::vector<std::uint8_t>> wire;
    std::size_t off = 0;
    for (const auto& s : batch) {
      if (s.device_id != p.id || s.car_id != p.car_id) {
        ctx.metrics.add_ingested(0, 0, static_cast<std::int64_t>(batch.size()));
        return forbidden("summary seq " + std::to_string(s.seq) + " is for device '" + s.device_id + "', car '" + s.car_id +
                         "'; this token belongs to device '" + p.id + "' of car '" + p.car_id + "'");
      }
      const auto* b = reinterpret_cast<const std::uint8_t*>(req.body.data()) + off;
      const std::size_t len = static_cast<std::size_t>(b[4]) | (static_cast<std::size_t>(b[5]) << 8);
      wire.emplace_back(b, b + len);
      off += len;
    }
    const DeviceHealth h = health_from_headers(req);
    // Estimation on ingest, before the commit, so that a batch's summaries, the device's health and
    // the estimates of the summaries stored go in one transaction (shared with the uploads that
    // commit at the same time; a crash leaves both or neither). An estimate that fails leaves its
    // summary without one; the acknowledgement never depends on the estimator.
    // Summaries the device has stored already (a retry of a batch whose response was lost) are
    // duplicates: they get no second estimate.
    std::vector<EstimateRow> estimates;
    const std::optional<CarRow> car = batch.empty() ? std::nullopt : ctx.store.car(p.car_id);
    if (car) {
      std::vector<std::uint64_t> seqs;
      for (const PsdSummary& s : batch) seqs.push_back(s.seq);
      const auto stored = ctx.store.stored_seqs(p.id, seqs);
      auto previous = ctx.store.latest_estimate(p.car_id);
      reads.end();  // not held through the estimates: an open snapshot delays the WAL's start-over
      estimates = ctx.estimation.estimate_batch(batch, *car, stored, std::move(previous));
    }
    reads.end();
    const std::int64_t now = utc_now_ms();
    const auto t0 = std::chrono::steady_clock::now();
    const auto results = ctx.store.insert_summaries(p.id, batch, wire, now, &h, &estimates);
    ctx.metrics.record_db(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    std::int64_t stored = 0, dup = 0;
    for (const IngestResult res : results) (res == IngestResult::kStored ? stored : dup)++;
    ctx.metrics.add_ingested(stored, dup, 0);
    bool estimated = false;
    for (std::size_t i = 0; i < batch.size(); ++i)
      if (results[i] == IngestResult::kStored)
        estimated |= std::any_of(estimates.begin(), estimates.end(), [&](const EstimateRow& e) { return e.seq == batch[i].seq; });
    if (estimated && ctx.feed) ctx.feed->publish_car(*car);  // (estimates only for a car found above)
    return upload_response(stored, dup, batch, results);
  }, kMaxBatch * kMaxSummaryBytes);

  // A device's health without summaries (the agent sends one after its heartbeat_s with nothing
  // to upload): its last-seen time and health as an upload would set them. The body is ignored.
  r.add("POST", "/api/v1/heartbeat", [&ctx](Request& req) {
    const Principal p = authenticate(ctx.store, req);
    if (p.kind == Principal::Kind::kNone) return unauthorized(p);
    if (p.kind != Principal::Kind::kDevice) return forbidden("only device tokens send heartbeats");
    const std::int64_t now = utc_now_ms();
    ctx.store.touch_device(p.id, now, health_from_headers(req));
    return json_response(200, {{"device_id", p.id}, {"received", format_iso8601_ms(now)}});
  }, 4096);
}

}  // namespace paxsense::server
