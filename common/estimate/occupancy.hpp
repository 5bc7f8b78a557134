#pragma once
// From a passenger count to what riders and GTFS-realtime are told.
//
// With seated capacity S and standing capacity T (rated capacity S + T, from the car class):
//   EMPTY                        n ≤ 5 % of S
//   MANY_SEATS_AVAILABLE         n < 50 % of S
//   FEW_SEATS_AVAILABLE          n < S
//   STANDING_ROOM_ONLY           n < S + 50 % of T
//   CRUSHED_STANDING_ROOM_ONLY   n < S + T
//   FULL                         n ≥ S + T
// load_percent = 100 · n / (S + T), as GTFS-realtime's occupancy_percentage (may exceed 100).

#include <string>

namespace paxsense::estimate {

enum class OccupancyStatus {
  kEmpty = 0,
  kManySeatsAvailable = 1,
  kFewSeatsAvailable = 2,
  kStandingRoomOnly = 3,
  kCrushedStandingRoomOnly = 4,
  kFull = 5,
  kNoDataAvailable = 7,
};

OccupancyStatus occupancy_status(double passengers, int seated, int standing);
double load_percent(double passengers, int seated, int standing);
// GTFS-realtime enum value names: "EMPTY", "MANY_SEATS_AVAILABLE", …
const char* to_string(OccupancyStatus s);

}  // namespace paxsense::estimate
