#include "server/api/views.hpp"

#include <cmath>

#include "common/util/time.hpp"

namespace paxsense::server {

using nlohmann::json;

json opt_time(const std::optional<std::int64_t>& ms) { return ms ? json(format_iso8601_ms(*ms)) : json(nullptr); }

bool device_silent(const ApiContext& ctx, const DeviceRow& d, std::int64_t now_ms) {
  return d.last_seen_ms && now_ms - *d.last_seen_ms > ctx.device_silent_after_ms;
}

bool sensor_fault(const DeviceRow& d) {
  return d.sensor_status && !d.sensor_status->empty() && *d.sensor_status != "ok" && *d.sensor_status != "starting" &&
         *d.sensor_status != "ended";
}

json car_view(ApiContext& ctx, const CarRow& c, bool full) {
  json j{{"car_id", c.car_id},
         {"label", c.label},
         {"car_class", c.car_class},
         {"train_id", c.train_id ? json(*c.train_id) : json(nullptr)},
         {"position", c.position ? json(*c.position) : json(nullptr)},
         {"retired", c.retired_ms.has_value()},
         {"calibration", c.calibration ? json::parse(*c.calibration) : json(nullptr)}};
  json device = nullptr;
  for (const auto& d : ctx.store.devices_of_car(c.car_id)) {
    if (d.revoked_ms) continue;
    device = {{"device_id", d.device_id},
              {"last_seen", opt_time(d.last_seen_ms)},
              {"silent", device_silent(ctx, d, utc_now_ms())},
              {"sensor_fault", sensor_fault(d)},
              {"agent_version", d.agent_version ? json(*d.agent_version) : json(nullptr)},
              {"spool_depth", d.spool_depth ? json(*d.spool_depth) : json(nullptr)},
              {"drops", d.drops ? json(*d.drops) : json(nullptr)},
              {"expires", opt_time(d.expires_ms)},
              {"uptime_s", d.uptime_s ? json(*d.uptime_s) : json(nullptr)},
              {"sensor_status", d.sensor_status ? json(*d.sensor_status) : json(nullptr)},
              {"dropped_samples", d.dropped_samples ? json(*d.dropped_samples) : json(nullptr)},
              {"cpu_temp_c", d.cpu_temp_c ? json(*d.cpu_temp_c) : json(nullptr)},
              {"clock_offset_s", d.clock_offset_ms ? json(static_cast<double>(*d.clock_offset_ms) / 1000.0) : json(nullptr)},
              {"clock_synchronized", d.clock_synced ? json(*d.clock_synced) : json(nullptr)}};
  }
  j["device"] = device;
  auto latest = ctx.store.latest_summary(c.car_id);
  if (latest) {
    json s = latest->summary;
    s["received"] = format_iso8601_ms(latest->received_ms);
    if (!full) {
      s.erase("psd");
      s.erase("frequency_hz");
    }
    j["latest_summary"] = s;
    j["last_upload"] = format_iso8601_ms(latest->received_ms);
  } else {
    j["latest_summary"] = nullptr;
    j["last_upload"] = nullptr;
  }
  if (auto e = ctx.store.latest_estimate(c.car_id)) {
    j["estimate"] = estimate_view(*e);
    j["estimate_status"] = "ok";
  } else {
    j["estimate"] = nullptr;
    j["estimate_status"] = "no estimate yet";
  }
  return j;
}

json estimate_view(const EstimateRow& e) {
  auto r1 = [](double v) { return std::round(v * 10) / 10; };
  return {{"passengers", r1(e.passengers)},      {"passengers_low", r1(e.passengers_low)},
          {"passengers_high", r1(e.passengers_high)}, {"load_percent", r1(e.load_percent)},
          {"occupancy_status", e.occupancy_status}, {"speed_kmh", r1(e.speed_kmh)},
          {"final", e.final},                    {"seq", e.seq},
          {"ride_seq", e.ride_seq},              {"n_avg", e.n_avg},
          {"ride_start", format_iso8601_ms(e.ride_start_ms)}, {"ride_end", format_iso8601_ms(e.ride_end_ms)},
          {"computed", format_iso8601_ms(e.computed_ms)},
          {"deviance_per_bin", e.deviance_per_bin ? json(std::round(*e.deviance_per_bin * 100) / 100) : json(nullptr)},
          {"poor_fit", e.poor_fit}};
}

std::string missing_summary_reason(ApiContext& ctx, const std::string& car_id, std::uint64_t seq) {
  const auto e = ctx.store.estimate(car_id, seq);
  if (e && !e->final)
    return "summary " + std::to_string(seq) + " of car '" + car_id + "' was an interim summary of ride " + std::to_string(e->ride_seq) +
           ", deleted once the ride's final summary was stored (its estimate is kept; the server's --keep-interim-summaries keeps "
           "them), or by retention";
  if (e) return "summary " + std::to_string(seq) + " of car '" + car_id + "' is no longer stored (retention; its estimate is kept)";
  return "no summary " + std::to_string(seq) + " for car '" + car_id + "'";
}

}  // namespace paxsense::server
