#include "agent/config.hpp"

#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "agent/health.hpp"
#include <nlohmann/json.hpp>

using namespace paxsense::agent;
using nlohmann::json;

namespace {
json good() {
  return {{"server_url", "https://127.0.0.1:8443"}, {"token", "t"}, {"car_id", "c1"}, {"device_id", "dev-c1"},
          {"spool_dir", "/tmp/x"}, {"source", {{"type", "simulator"}, {"seed", 3}}}};
}
std::string error_of(const json& j) {
  try {
    agent_config_from_json(j);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("agent config: defaults and validation naming the key", "[config]") {
  const AgentConfig c = agent_config_from_json(good());
  CHECK(c.interim_s == 20);
  CHECK(c.fs_hz == 100);
  CHECK(c.source.seed == 3);
  CHECK(c.source.realtime);
  auto j = good();
  j.erase("server_url");
  CHECK(error_of(j).find("'server_url'") != std::string::npos);
  j = good();
  j["server_url"] = "ftp://x";
  CHECK(error_of(j).find("server_url") != std::string::npos);
  j = good();
  j.erase("token");
  CHECK(error_of(j).find("token") != std::string::npos);
  j = good();
  j["car_id"] = "bad id";
  CHECK(error_of(j).find("car_id") != std::string::npos);
  j = good();
  j["interim_s"] = -1;
  CHECK(error_of(j).find("interim_s") != std::string::npos);
  CHECK(c.heartbeat_s == 300);
  j = good();
  j["heartbeat_s"] = 0;  // none
  CHECK(agent_config_from_json(j).heartbeat_s == 0);
  j["heartbeat_s"] = -5;
  CHECK(error_of(j) == "'heartbeat_s' must be in 0-86400, got -5");
  j["heartbeat_s"] = "often";
  CHECK(error_of(j) == "'heartbeat_s' must be a number");
  j = good();
  j["source"] = {{"type", "replay"}};
  CHECK(error_of(j).find("missing key 'file'") != std::string::npos);
  j = good();
  j["source"] = {{"type", "camera"}};
  CHECK(error_of(j).find("source.type") != std::string::npos);
}

TEST_CASE("CPU temperature from a thermal zone file, in °C; absent when unreadable", "[agent][health]") {
  const auto p = std::filesystem::temp_directory_path() / ("paxsense-thermal-" + std::to_string(::getpid()));
  {
    std::ofstream(p) << "48312\n";
  }
  CHECK(paxsense::agent::read_cpu_temp_c(p.string()) == Approx(48.312));
  {
    std::ofstream(p) << "garbage\n";
  }
  CHECK_FALSE(paxsense::agent::read_cpu_temp_c(p.string()));
  std::filesystem::remove(p);
  CHECK_FALSE(paxsense::agent::read_cpu_temp_c(p.string()));
}

TEST_CASE("agent config: server key pins, one or a list, checked as SHA-256 hex", "[config]") {
  const std::string a(64, 'a'), b = "0123456789ABCDEF0123456789abcdef0123456789abcdef0123456789ABCDEF";
  CHECK(agent_config_from_json(good()).server_key_sha256.empty());
  auto j = good();
  j["server_key_sha256"] = a;
  CHECK(agent_config_from_json(j).server_key_sha256 == std::vector<std::string>{a});
  j["server_key_sha256"] = json::array({a, b});  // the key in use and the next one; any case
  const auto pins = agent_config_from_json(j).server_key_sha256;
  REQUIRE(pins.size() == 2);
  CHECK(pins[1] == "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef");
  for (const json& bad : {json(a.substr(1)), json(a + "0"), json(std::string(63, 'a') + "g"), json::array(), json::array({a, 5}), json(7)}) {
    j["server_key_sha256"] = bad;
    INFO(bad.dump());
    CHECK(error_of(j).find("'server_key_sha256'") != std::string::npos);
  }
}
