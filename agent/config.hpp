#pragma once
// Agent configuration: a JSON file (default /etc/paxsense/agent.json), validated on load.
//
// {
//   "server_url": "https://fleet.example:8443",   required
//   "token": "…" | "token_file": "/etc/paxsense/token",  one required; the file is read again
//                                                   when it changes (a new token, same device id)
//   "ca_file": "/etc/paxsense/ca.pem",              optional (system store otherwise)
//   "server_key_sha256": "hex" | ["hex", …],        optional public-key pins (64 hex digits each,
//                                                   the SPKI SHA-256 the server logs at start);
//                                                   the key in use and the next one when it changes
//   "car_id": "car-101", "device_id": "dev-…",      required (as issued by the server)
//   "spool_dir": "/var/lib/paxsense",               required
//   "source": {"type": "simulator"|"replay"|"lsm9ds1"|"iio", …},
//   "fs_hz": 100, "nperseg": 1024, "interim_s": 20, "position_m": 0,
//   "batch_size": 50, "spool_max_records": 100000, "spool_max_mb": 0 (no cap),
//   "backoff_initial_s": 1, "backoff_max_s": 300,
//   "heartbeat_s": 300 (0: none),                   with nothing to upload for this long, the
//                                                   agent's health alone (POST /api/v1/heartbeat)
//   "record": {"dir": "/var/lib/paxsense/raw", "max_file_mb": 50, "max_total_mb": 500}   optional
// }
// Source keys: simulator {"seed", "rides", "realtime" (default true), "time_scale" (1),
// "car_class", "noise_ug_per_rthz"}; replay {"file", "realtime" (bool)}; lsm9ds1 {"bus"
// ("/dev/i2c-1"), "odr_hz" (119|238|476|952), "accel_bw_hz" (50|105|211|408), "ag_address"
// (0x6A), "mag_address" (0x1C), "magnetometer" (true)}; iio {"device" (a sysfs directory or a
// device name, "lsm9ds1"), "rate_hz" (100)}. A live source's rate replaces fs_hz.
// Errors: ConfigError naming the key.

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace paxsense::agent {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SourceConfig {
  std::string type;  // simulator | replay | lsm9ds1 | iio
  // simulator
  std::uint64_t seed = 1;
  int rides = 1000000;
  double time_scale = 1.0;
  std::string car_class = "metro-zhou2009";
  double noise_ug_per_rthz = 150.0;
  // simulator and replay
  bool realtime = true;
  // replay
  std::string file;
  // lsm9ds1
  std::string bus = "/dev/i2c-1";
  int odr_hz = 119;
  int accel_bw_hz = 50;
  int ag_address = 0x6A;
  int mag_address = 0x1C;
  bool magnetometer = true;
  // iio
  std::string iio_device = "lsm9ds1";  // a sysfs directory or a device name
  double rate_hz = 100.0;
};

struct AgentConfig {
  std::string server_url;
  std::string token;
  std::string token_file;  // where token came from, when it did: read again when it changes (Uploader)
  std::string ca_file;
  std::vector<std::string> server_key_sha256;  // lowercase; empty: no pin
  bool tls_verify = true;
  std::string car_id;
  std::string device_id;
  std::string spool_dir;
  SourceConfig source;
  double fs_hz = 100.0;
  int nperseg = 1024;
  double interim_s = 20.0;
  double position_m = 0.0;
  int batch_size = 50;
  std::int64_t spool_max_records = 100000;
  double spool_max_mb = 0;  // hard cap on the spool file (0: none); beyond it new summaries are dropped, counted
  double backoff_initial_s = 1.0;
  double backoff_max_s = 300.0;
  // With nothing to upload for this long, the agent sends its health alone, so that the server
  // can tell a car with nothing to say (parked, or its sensor failed) from one it cannot hear;
  // 0: never (the server then calls a quiet car silent after its --device-silent-after).
  double heartbeat_s = 300.0;
  // "record": {"dir", "max_file_mb" (50), "max_total_mb" (500)}: raw samples to CSV; off without it.
  std::string record_dir;
  double record_max_file_mb = 50, record_max_total_mb = 500;
};

AgentConfig agent_config_from_json(const nlohmann::json& j);
// A token file's token: its first line without trailing spaces or CR; empty when that is empty;
// nullopt when the file cannot be read. (The config load and the uploader's reread.)
std::optional<std::string> read_token_file(const std::string& path);
AgentConfig load_agent_config(const std::string& path);

}  // namespace paxsense::agent
