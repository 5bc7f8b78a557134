#pragma once
// The feed's JSON messages (version 1; docs/feed.md is the contract). Every message is an
// object with "type", "version" and "server_time"; cars carry the same fields as the REST car
// view without the summary, so signage and dashboards render both the same way.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/api/api.hpp"

namespace paxsense::server::feed {

inline constexpr int kVersion = 1;

// A car for the feed: id, label, train, position, estimate (or null), last upload, device health.
nlohmann::json car(ApiContext& ctx, const CarRow& c);
// A train with its cars in the direction of travel, and the line it runs on (or null).
nlohmann::json train(ApiContext& ctx, const TrainRow& t);

nlohmann::json envelope(const std::string& type);
// {"type":"snapshot", "selection":…, "trains":[…], "cars_without_train":[…] (only for all)}
nlohmann::json snapshot(ApiContext& ctx, const nlohmann::json& selection, const std::vector<std::string>& trains, bool all);
nlohmann::json car_update(ApiContext& ctx, const CarRow& c);
nlohmann::json train_update(ApiContext& ctx, const TrainRow& t);
nlohmann::json train_removed(const std::string& train_id);
nlohmann::json heartbeat();
nlohmann::json error(const std::string& code, const std::string& message);

}  // namespace paxsense::server::feed
