#pragma once
// GTFS-realtime VehiclePositions from the fleet's latest estimates: one entity per train with
// vehicle-level occupancy and one CarriageDetails per car in the direction of travel.
//
// - A car's estimate counts while it is younger than stale_after_ms and its spectrum fits the
//   model (not poor_fit); an older one, a poor fit (or none) is NO_DATA_AVAILABLE with
//   occupancy_percentage -1.
// - The train's occupancy is that of all its cars with data together: passengers and capacity
//   summed, status by the same thresholds as a car (common/estimate/occupancy.hpp). A train
//   with no car with data is NO_DATA_AVAILABLE without a percentage.
// - last_modified_ms: the newest change of content (an estimate, a consist, or an estimate
//   going stale), for Last-Modified / If-Modified-Since.

#include <cstdint>
#include <string>

#include "server/store/store.hpp"

namespace paxsense::server {

struct VehiclePositionsFeed {
  std::string protobuf;  // a serialized transit_realtime.FeedMessage
  std::string json;      // the same message as JSON (proto field names), for debugging
  std::int64_t last_modified_ms = 0;
};

inline constexpr std::int64_t kGtfsStaleAfterMs = 30 * 60 * 1000;

VehiclePositionsFeed vehicle_positions(Store& store, std::int64_t now_ms, std::int64_t stale_after_ms = kGtfsStaleAfterMs);

}  // namespace paxsense::server
