#pragma once
// PsdSummary: what one ride (or a ride so far) of one car looks like to the estimator.
//
// Produced by the agent (and the CLI) from the common pipeline, carried in the binary wire format
// of summary/codec.hpp, stored by the server. The spectrum is the one-sided Welch PSD of vertical
// acceleration (gravity removed) in (m/s²)²/Hz, bins first_bin … first_bin + psd.size() − 1 of an
// nperseg-point transform at fs_hz, i.e. bin k is at k·fs_hz/nperseg Hz.

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace paxsense {

struct PsdSummary {
  std::uint8_t version = 1;
  std::string device_id;         // 1–32 chars of [A-Za-z0-9._-]
  std::string car_id;            // same rule
  std::uint64_t seq = 0;         // per device, strictly increasing; the idempotency key
  std::uint32_t ride_seq = 0;    // per device; interim and final summaries of one ride share it
  bool final = true;             // false: an interim summary of a ride still in progress
  bool cruise_only = false;      // the PSD covers only the ride's steady-speed part
  std::int64_t ride_start_ms = 0;  // UTC ms since the epoch
  std::int64_t ride_end_ms = 0;    // UTC ms; for an interim summary, the time it was made
  double fs_hz = 0.0;
  std::uint32_t nperseg = 0;
  std::uint32_t n_avg = 0;       // Welch segments averaged
  double rms_mps2 = 0.0;         // rms of vertical acceleration over the ride, gravity removed
  double position_m = 0.0;       // sensor position along the body from its centre (+ towards end 1)
  std::uint32_t first_bin = 0;
  std::vector<double> psd;       // (m/s²)²/Hz

  double frequency_hz(std::size_t i) const {
    return static_cast<double>(first_bin + i) * fs_hz / static_cast<double>(nperseg);
  }
};

// Picks the bins of a full one-sided PSD (size nperseg/2+1) covering [f_lo_hz, f_hi_hz].
void set_band(PsdSummary* s, const std::vector<double>& full_psd, double f_lo_hz, double f_hi_hz);

// Default band: 0.3–30 Hz holds the rigid modes (~1 Hz) and the first bending mode (8–13 Hz).
inline constexpr double kBandLowHz = 0.3;
inline constexpr double kBandHighHz = 30.0;

// True when id is 1–32 chars of [A-Za-z0-9._-] (device, car, train and line ids; case matters).
bool valid_id(const std::string& id);

// JSON form for humans and the REST API: times as ISO 8601 plus ms, frequencies alongside.
// from_json uses at(): a missing key throws nlohmann::json::out_of_range.
void to_json(nlohmann::json& j, const PsdSummary& s);
void from_json(const nlohmann::json& j, PsdSummary& s);

}  // namespace paxsense
