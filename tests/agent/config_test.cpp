#include "agent/config.hpp"

#include <catch2/catch.hpp>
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
  j = good();
  j["source"] = {{"type", "replay"}};
  CHECK(error_of(j).find("missing key 'file'") != std::string::npos);
  j = good();
  j["source"] = {{"type", "camera"}};
  CHECK(error_of(j).find("source.type") != std::string::npos);
}
