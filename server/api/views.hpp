#pragma once
// JSON views of stored rows, shared by the car and train handlers.

#include <nlohmann/json.hpp>

#include "server/api/api.hpp"

namespace paxsense::server {

// A car with its device health and latest summary. `full` includes the summary's spectrum.
// Until the estimator runs on ingest, "estimate" is null with "estimate_status" saying so.
nlohmann::json car_view(ApiContext& ctx, const CarRow& car, bool full);
nlohmann::json estimate_view(const EstimateRow& e);
// An optional UTC ms time as ISO 8601, or null.
nlohmann::json opt_time(const std::optional<std::int64_t>& ms);

}  // namespace paxsense::server
