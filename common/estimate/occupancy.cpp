#include "common/estimate/occupancy.hpp"

namespace paxsense::estimate {

OccupancyStatus occupancy_status(double n, int seated, int standing) {
  const double s = seated, t = standing;
  if (n <= 0.05 * s) return OccupancyStatus::kEmpty;
  if (n < 0.5 * s) return OccupancyStatus::kManySeatsAvailable;
  if (n < s) return OccupancyStatus::kFewSeatsAvailable;
  if (n < s + 0.5 * t) return OccupancyStatus::kStandingRoomOnly;
  if (n < s + t) return OccupancyStatus::kCrushedStandingRoomOnly;
  return OccupancyStatus::kFull;
}

double load_percent(double n, int seated, int standing) {
  const int cap = seated + standing;
  return cap > 0 ? 100.0 * n / cap : 0.0;
}

const char* to_string(OccupancyStatus s) {
  switch (s) {
    case OccupancyStatus::kEmpty: return "EMPTY";
    case OccupancyStatus::kManySeatsAvailable: return "MANY_SEATS_AVAILABLE";
    case OccupancyStatus::kFewSeatsAvailable: return "FEW_SEATS_AVAILABLE";
    case OccupancyStatus::kStandingRoomOnly: return "STANDING_ROOM_ONLY";
    case OccupancyStatus::kCrushedStandingRoomOnly: return "CRUSHED_STANDING_ROOM_ONLY";
    case OccupancyStatus::kFull: return "FULL";
    case OccupancyStatus::kNoDataAvailable: return "NO_DATA_AVAILABLE";
  }
  return "NO_DATA_AVAILABLE";
}

}  // namespace paxsense::estimate
