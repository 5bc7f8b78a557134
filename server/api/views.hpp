#pragma once
// JSON views of stored rows, shared by the car and train handlers.

#include <nlohmann/json.hpp>

#include "server/api/api.hpp"

namespace paxsense::server {

// A car with its device health and latest summary. `full` includes the summary's spectrum.
// Until the car has an estimate (no upload yet, or none the model could use), "estimate" is null
// with "estimate_status" saying so.
nlohmann::json car_view(ApiContext& ctx, const CarRow& car, bool full);
nlohmann::json estimate_view(const EstimateRow& e);
// An optional UTC ms time as ISO 8601, or null.
nlohmann::json opt_time(const std::optional<std::int64_t>& ms);
// A device heard from before (an upload or a heartbeat) but not within ctx.device_silent_after_ms
// of now_ms.
bool device_silent(const ApiContext& ctx, const DeviceRow& d, std::int64_t now_ms);
// Whether the device's last word on its sensor says it is not working: anything but "ok",
// "starting" (the agent's first seconds) and "ended" (a replayed log has run out).
bool sensor_fault(const DeviceRow& d);
// Why the car's summary seq is not stored, for an error message: an interim summary deleted once
// its ride's final summary was stored, one deleted by retention (its estimate tells which), or
// none with that seq.
std::string missing_summary_reason(ApiContext& ctx, const std::string& car_id, std::uint64_t seq);

}  // namespace paxsense::server
