#pragma once
// RideKey: which ride a summary (or an estimate of one) is of, across a car's summaries.
//
// A ride's interim summaries and its final one share the key. ride_seq alone does not tell rides
// apart: an agent restarted during a ride numbers its next ride as the one cut short (whose final
// summary never comes), so the ride's start is part of the key; and each of a car's devices (a
// replaced one, say) numbers its rides on its own, so the device is too. The key refers to the
// device id it was made from (a string_view): it lives no longer than that summary or row.

#include <compare>
#include <cstdint>
#include <string_view>

#include "common/summary/summary.hpp"

namespace paxsense {

struct RideKey {
  std::string_view device_id;
  std::uint32_t ride_seq = 0;
  std::int64_t ride_start_ms = 0;

  friend bool operator==(const RideKey&, const RideKey&) = default;
  friend auto operator<=>(const RideKey&, const RideKey&) = default;
};

inline RideKey ride_of(const PsdSummary& s) { return {s.device_id, s.ride_seq, s.ride_start_ms}; }

}  // namespace paxsense
