#include "server/api/views.hpp"

#include "common/util/time.hpp"

namespace paxsense::server {

using nlohmann::json;

namespace {
json opt_time(const std::optional<std::int64_t>& ms) { return ms ? json(format_iso8601_ms(*ms)) : json(nullptr); }
}  // namespace

json car_view(ApiContext& ctx, const CarRow& c, bool full) {
  json j{{"car_id", c.car_id},
         {"label", c.label},
         {"car_class", c.car_class},
         {"train_id", c.train_id ? json(*c.train_id) : json(nullptr)},
         {"position", c.position ? json(*c.position) : json(nullptr)},
         {"retired", c.retired_ms.has_value()}};
  json device = nullptr;
  for (const auto& d : ctx.store.devices_of_car(c.car_id)) {
    if (d.revoked_ms) continue;
    device = {{"device_id", d.device_id},
              {"last_seen", opt_time(d.last_seen_ms)},
              {"agent_version", d.agent_version ? json(*d.agent_version) : json(nullptr)},
              {"spool_depth", d.spool_depth ? json(*d.spool_depth) : json(nullptr)},
              {"drops", d.drops ? json(*d.drops) : json(nullptr)}};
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
  j["estimate"] = nullptr;
  j["estimate_status"] = "no estimate yet";
  return j;
}

}  // namespace paxsense::server
