#include "agent/config.hpp"

#include <cctype>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/summary/summary.hpp"

namespace paxsense::agent {

using nlohmann::json;

namespace {

std::string str(const json& j, const char* key, bool required, const std::string& def = "") {
  if (!j.contains(key)) {
    if (required) throw ConfigError(std::string("missing key '") + key + "'");
    return def;
  }
  if (!j[key].is_string()) throw ConfigError(std::string("'") + key + "' must be a string");
  return j[key].get<std::string>();
}

double num(const json& j, const char* key, double def, double lo, double hi) {
  if (!j.contains(key)) return def;
  if (!j[key].is_number()) throw ConfigError(std::string("'") + key + "' must be a number");
  const double v = j[key].get<double>();
  if (v < lo || v > hi) {
    std::ostringstream o;
    o << "'" << key << "' must be in " << lo << "-" << hi << ", got " << v;
    throw ConfigError(o.str());
  }
  return v;
}

// "server_key_sha256": one pin or a list of them, each 64 hex digits in either case (kept in lowercase).
std::vector<std::string> key_pins(const json& j) {
  std::vector<std::string> pins;
  if (!j.contains("server_key_sha256")) return pins;
  const json& v = j["server_key_sha256"];
  const auto add = [&pins](const json& e) {
    if (!e.is_string()) throw ConfigError("'server_key_sha256' must be a string or a list of strings");
    std::string h = e.get<std::string>();
    for (char& ch : h) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (h.size() != 64 || h.find_first_not_of("0123456789abcdef") != std::string::npos)
      throw ConfigError("'server_key_sha256' must be 64 hex digits (the SHA-256 of the server's public key), got '" + e.get<std::string>() + "'");
    pins.push_back(std::move(h));
  };
  if (v.is_array()) {
    if (v.empty()) throw ConfigError("'server_key_sha256' is an empty list; leave it out for no pin");
    for (const auto& e : v) add(e);
  } else {
    add(v);
  }
  return pins;
}

bool boolean(const json& j, const char* key, bool def) {
  if (!j.contains(key)) return def;
  if (!j[key].is_boolean()) throw ConfigError(std::string("'") + key + "' must be true or false");
  return j[key].get<bool>();
}

}  // namespace

std::optional<std::string> read_token_file(const std::string& path) {
  std::ifstream f(path);
  if (!f) return std::nullopt;
  std::string token;
  std::getline(f, token);
  while (!token.empty() && (token.back() == '\r' || token.back() == ' ')) token.pop_back();
  return token;
}

AgentConfig agent_config_from_json(const json& j) {
  if (!j.is_object()) throw ConfigError("config must be a JSON object");
  AgentConfig c;
  c.server_url = str(j, "server_url", true);
  if (c.server_url.rfind("https://", 0) != 0 && c.server_url.rfind("http://", 0) != 0)
    throw ConfigError("'server_url' must start with https:// (or http:// for testing)");
  c.token = str(j, "token", false);
  const std::string token_file = str(j, "token_file", false);
  if (c.token.empty() && token_file.empty()) throw ConfigError("one of 'token' or 'token_file' is required");
  if (!c.token.empty() && !token_file.empty()) throw ConfigError("give 'token' or 'token_file', not both");
  if (!token_file.empty()) {
    c.token_file = token_file;
    const auto token = read_token_file(token_file);
    if (!token) throw ConfigError("'token_file': cannot read '" + token_file + "'");
    if (token->empty()) throw ConfigError("'token_file': '" + token_file + "' is empty");
    c.token = *token;
  }
  c.ca_file = str(j, "ca_file", false);
  c.server_key_sha256 = key_pins(j);
  c.tls_verify = boolean(j, "tls_verify", true);
  c.car_id = str(j, "car_id", true);
  if (!valid_id(c.car_id)) throw ConfigError("'car_id' must be 1-32 chars of [A-Za-z0-9._-]");
  c.device_id = str(j, "device_id", true);
  if (!valid_id(c.device_id)) throw ConfigError("'device_id' must be 1-32 chars of [A-Za-z0-9._-]");
  c.spool_dir = str(j, "spool_dir", true);
  c.fs_hz = num(j, "fs_hz", c.fs_hz, 10, 1000);
  c.nperseg = static_cast<int>(num(j, "nperseg", c.nperseg, 64, 8192));
  c.interim_s = num(j, "interim_s", c.interim_s, 0, 3600);
  c.position_m = num(j, "position_m", c.position_m, -50, 50);
  c.batch_size = static_cast<int>(num(j, "batch_size", c.batch_size, 1, 500));
  c.spool_max_records = static_cast<std::int64_t>(num(j, "spool_max_records", 100000, 10, 1e8));
  c.spool_max_mb = num(j, "spool_max_mb", 0, 0, 1e6);
  c.backoff_initial_s = num(j, "backoff_initial_s", c.backoff_initial_s, 0.01, 3600);
  c.backoff_max_s = num(j, "backoff_max_s", c.backoff_max_s, c.backoff_initial_s, 86400);
  c.heartbeat_s = num(j, "heartbeat_s", c.heartbeat_s, 0, 86400);

  if (j.contains("record")) {
    if (!j["record"].is_object()) throw ConfigError("'record' must be an object");
    const json& r = j["record"];
    c.record_dir = str(r, "dir", true);
    c.record_max_file_mb = num(r, "max_file_mb", 50, 0.01, 4096);
    c.record_max_total_mb = num(r, "max_total_mb", 500, c.record_max_file_mb, 1e6);
  }
  if (!j.contains("source") || !j["source"].is_object()) throw ConfigError("missing object 'source'");
  const json& s = j["source"];
  c.source.type = str(s, "type", true);
  if (c.source.type == "simulator") {
    c.source.seed = static_cast<std::uint64_t>(num(s, "seed", 1, 0, 9e15));
    c.source.rides = static_cast<int>(num(s, "rides", 1000000, 1, 1e9));
    c.source.realtime = boolean(s, "realtime", true);
    c.source.time_scale = num(s, "time_scale", 1.0, 0.01, 1000);
    c.source.car_class = str(s, "car_class", false, c.source.car_class);
    c.source.noise_ug_per_rthz = num(s, "noise_ug_per_rthz", 150, 0, 1e5);
  } else if (c.source.type == "replay") {
    c.source.file = str(s, "file", true);
    c.source.realtime = boolean(s, "realtime", false);
  } else if (c.source.type == "lsm9ds1") {
    c.source.bus = str(s, "bus", false, c.source.bus);
    c.source.odr_hz = static_cast<int>(num(s, "odr_hz", 119, 119, 952));
    if (c.source.odr_hz != 119 && c.source.odr_hz != 238 && c.source.odr_hz != 476 && c.source.odr_hz != 952)
      throw ConfigError("'source.odr_hz' must be 119, 238, 476 or 952");
    c.source.accel_bw_hz = static_cast<int>(num(s, "accel_bw_hz", 50, 50, 408));
    if (c.source.accel_bw_hz != 50 && c.source.accel_bw_hz != 105 && c.source.accel_bw_hz != 211 && c.source.accel_bw_hz != 408)
      throw ConfigError("'source.accel_bw_hz' must be 50, 105, 211 or 408");
    c.source.ag_address = static_cast<int>(num(s, "ag_address", 0x6A, 0x08, 0x77));
    c.source.mag_address = static_cast<int>(num(s, "mag_address", 0x1C, 0x08, 0x77));
    c.source.magnetometer = boolean(s, "magnetometer", true);
  } else if (c.source.type == "iio") {
    c.source.iio_device = str(s, "device", false, c.source.iio_device);
    c.source.rate_hz = num(s, "rate_hz", 100, 10, 1000);
  } else {
    throw ConfigError("'source.type' must be simulator, replay, lsm9ds1 or iio");
  }
  return c;
}

AgentConfig load_agent_config(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw ConfigError("cannot open config file '" + path + "'");
  json j;
  try {
    j = json::parse(f);
  } catch (const json::parse_error& e) {
    throw ConfigError(path + ": not valid JSON: " + e.what());
  }
  try {
    return agent_config_from_json(j);
  } catch (const ConfigError& e) {
    throw ConfigError(path + ": " + e.what());
  }
}

}  // namespace paxsense::agent
