#include "common/summary/summary.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/util/time.hpp"

namespace paxsense {

void set_band(PsdSummary* s, const std::vector<double>& full_psd, double f_lo_hz, double f_hi_hz) {
  if (s->nperseg == 0 || s->fs_hz <= 0) throw std::invalid_argument("set_band: fs_hz and nperseg first");
  const double df = s->fs_hz / s->nperseg;
  auto lo = static_cast<std::size_t>(std::ceil(f_lo_hz / df - 1e-9));
  auto hi = static_cast<std::size_t>(std::floor(f_hi_hz / df + 1e-9));
  if (hi >= full_psd.size()) hi = full_psd.size() - 1;
  if (lo > hi) throw std::invalid_argument("set_band: empty band");
  s->first_bin = static_cast<std::uint32_t>(lo);
  s->psd.assign(full_psd.begin() + static_cast<std::ptrdiff_t>(lo), full_psd.begin() + static_cast<std::ptrdiff_t>(hi) + 1);
}

bool valid_id(const std::string& id) {
  if (id.empty() || id.size() > 32) return false;
  for (char c : id)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' || c == '-'))
      return false;
  return true;
}

void to_json(nlohmann::json& j, const PsdSummary& s) {
  std::vector<double> f(s.psd.size());
  for (std::size_t i = 0; i < f.size(); ++i) f[i] = s.frequency_hz(i);
  j = nlohmann::json{{"version", s.version},
                     {"device_id", s.device_id},
                     {"car_id", s.car_id},
                     {"seq", s.seq},
                     {"ride_seq", s.ride_seq},
                     {"final", s.final},
                     {"cruise_only", s.cruise_only},
                     {"ride_start", format_iso8601_ms(s.ride_start_ms)},
                     {"ride_end", format_iso8601_ms(s.ride_end_ms)},
                     {"ride_start_ms", s.ride_start_ms},
                     {"ride_end_ms", s.ride_end_ms},
                     {"duration_s", static_cast<double>(s.ride_end_ms - s.ride_start_ms) / 1000.0},
                     {"fs_hz", s.fs_hz},
                     {"nperseg", s.nperseg},
                     {"n_avg", s.n_avg},
                     {"rms_mps2", s.rms_mps2},
                     {"position_m", s.position_m},
                     {"first_bin", s.first_bin},
                     {"frequency_hz", f},
                     {"psd", s.psd}};
}

void from_json(const nlohmann::json& j, PsdSummary& s) {
  s.version = j.at("version").get<std::uint8_t>();
  s.device_id = j.at("device_id").get<std::string>();
  s.car_id = j.at("car_id").get<std::string>();
  s.seq = j.at("seq").get<std::uint64_t>();
  s.ride_seq = j.at("ride_seq").get<std::uint32_t>();
  s.final = j.at("final").get<bool>();
  s.cruise_only = j.value("cruise_only", false);
  s.ride_start_ms = j.at("ride_start_ms").get<std::int64_t>();
  s.ride_end_ms = j.at("ride_end_ms").get<std::int64_t>();
  s.fs_hz = j.at("fs_hz").get<double>();
  s.nperseg = j.at("nperseg").get<std::uint32_t>();
  s.n_avg = j.at("n_avg").get<std::uint32_t>();
  s.rms_mps2 = j.at("rms_mps2").get<double>();
  s.position_m = j.at("position_m").get<double>();
  s.first_bin = j.at("first_bin").get<std::uint32_t>();
  s.psd = j.at("psd").get<std::vector<double>>();
}

}  // namespace paxsense
