#include "common/sim/line.hpp"

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>

namespace paxsense::sim {

using nlohmann::json;

Line line_from_json(const json& j) {
  auto bad = [](const std::string& w) { throw std::invalid_argument("line: " + w); };
  if (!j.is_object()) bad("must be a JSON object");
  Line line;
  line.dwell_s = j.value("dwell_s", 30.0);
  line.accel_mps2 = j.value("accel_mps2", 1.0);
  if (!(line.dwell_s >= 0 && line.dwell_s <= 3600)) bad("'dwell_s' must be 0-3600");
  if (!(line.accel_mps2 >= 0.1 && line.accel_mps2 <= 3)) bad("'accel_mps2' must be 0.1-3");
  if (!j.contains("segments") || !j["segments"].is_array() || j["segments"].empty()) bad("'segments' must be a non-empty array");
  for (std::size_t i = 0; i < j["segments"].size(); ++i) {
    const json& s = j["segments"][i];
    const std::string at = "segments[" + std::to_string(i) + "].";
    Segment g;
    try {
      g.length_m = s.at("length_m").get<double>();
      g.track_class = s.at("track_class").get<int>();
      g.segment_seed = s.at("segment_seed").get<std::uint64_t>();
      g.cruise_kmh = s.at("cruise_kmh").get<double>();
      g.passengers = s.at("passengers").get<int>();
    } catch (const json::exception& e) {
      bad(at + ": " + e.what());
    }
    if (!(g.length_m >= 50 && g.length_m <= 50000)) bad(at + "length_m must be 50-50000");
    if (g.track_class < 1 || g.track_class > 6) bad(at + "track_class must be 1-6");
    if (!(g.cruise_kmh >= 5 && g.cruise_kmh <= 200)) bad(at + "cruise_kmh must be 5-200");
    if (g.passengers < 0 || g.passengers > 2000) bad(at + "passengers must be 0-2000");
    line.segments.push_back(g);
  }
  return line;
}

json line_to_json(const Line& line) {
  json segs = json::array();
  for (const auto& s : line.segments)
    segs.push_back({{"length_m", s.length_m}, {"track_class", s.track_class}, {"segment_seed", s.segment_seed},
                    {"cruise_kmh", s.cruise_kmh}, {"passengers", s.passengers}});
  return {{"dwell_s", line.dwell_s}, {"accel_mps2", line.accel_mps2}, {"segments", segs}};
}

Line load_line_file(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::invalid_argument("cannot open line file '" + path + "'");
  json j;
  try {
    j = json::parse(f);
  } catch (const json::parse_error& e) {
    throw std::invalid_argument(path + ": not valid JSON: " + e.what());
  }
  return line_from_json(j);
}

Line random_line(std::uint64_t seed, int rides, int capacity) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> len(600, 2500), kmh(40, 80);
  std::uniform_int_distribution<int> cls(3, 6);
  std::normal_distribution<double> change(0.0, std::max(1.0, capacity * 0.15));
  Line line;
  double pax = std::uniform_real_distribution<double>(0, capacity * 0.5)(rng);
  for (int i = 0; i < rides; ++i) {
    Segment s;
    s.length_m = std::round(len(rng));
    s.cruise_kmh = std::round(kmh(rng));
    s.track_class = cls(rng);
    s.segment_seed = rng();
    pax = std::clamp(pax + change(rng), 0.0, static_cast<double>(capacity));
    s.passengers = static_cast<int>(std::lround(pax));
    line.segments.push_back(s);
  }
  return line;
}

}  // namespace paxsense::sim
