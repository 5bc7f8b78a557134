#pragma once
// A simulated line: the segments between stations one car runs over, and its load on each.
//
// JSON form (paxsense simulate --line FILE, the agent's simulator source):
// {
//   "dwell_s": 30,                 // stop length at every station (default 30)
//   "accel_mps2": 1.0,             // traction and braking (default 1.0)
//   "segments": [                  // one ride each, in order
//     {"length_m": 1200, "track_class": 4, "segment_seed": 11, "cruise_kmh": 60, "passengers": 35},
//     …
//   ]
// }
// "passengers" is the load during that ride; it changes only at the station before it.

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace paxsense::sim {

struct Segment {
  double length_m = 1000.0;
  int track_class = 4;
  std::uint64_t segment_seed = 1;
  double cruise_kmh = 60.0;
  int passengers = 0;
};

struct Line {
  double dwell_s = 30.0;
  double accel_mps2 = 1.0;
  std::vector<Segment> segments;
};

// Validates ranges; throws std::invalid_argument naming the field.
Line line_from_json(const nlohmann::json& j);
nlohmann::json line_to_json(const Line& line);
Line load_line_file(const std::string& path);

// A random line of `rides` segments: lengths 600–2500 m, cruise 40–80 km/h, classes 3–6,
// passengers a random walk in [0, capacity]. Deterministic by seed.
Line random_line(std::uint64_t seed, int rides, int capacity);

}  // namespace paxsense::sim
