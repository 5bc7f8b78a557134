// paxsense-agent as a systemd service: READY / WATCHDOG / STOPPING over a notify socket (the
// protocol systemd speaks, here with a socket of the test's own), and SIGHUP reopening the log
// file after rotation.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <tuple>
#include <vector>

#include "common/util/version.hpp"
#include "integration/notify_socket.hpp"
#include "integration/process.hpp"
#include "integration/server_fixture.hpp"
#include "test_paths.hpp"

using namespace paxsense::testing;
using nlohmann::json;

namespace {
std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
}  // namespace

TEST_CASE("agent under systemd: ready, watchdog pings, stopping; SIGHUP reopens the log", "[integration][agent][systemd]") {
  ServerFixture srv("daemon");
  auto [dev, token] = srv.provision("car-5");
  NotifySocket notify(srv.dir() / "notify.sock");
  {
    std::ofstream f(srv.dir() / "agent.json");
    f << json{{"server_url", srv.url()}, {"token", token}, {"ca_file", srv.ca_file()}, {"car_id", "car-5"}, {"device_id", dev},
              {"spool_dir", (srv.dir() / "spool").string()},
              {"source", {{"type", "simulator"}, {"seed", 5}, {"realtime", true}, {"time_scale", 20}}}}.dump();
  }
  const auto log = srv.dir() / "agent.log";
  ::setenv("NOTIFY_SOCKET", notify.path().c_str(), 1);
  ::setenv("WATCHDOG_USEC", "600000", 1);  // WatchdogSec=0.6: pings every 0.3 s
  Process agent({PAXSENSE_AGENT_BIN, "--config", (srv.dir() / "agent.json").string(), "--log-file", log.string()},
                (srv.dir() / "agent-stderr.log").string());
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");

  CHECK(notify.wait_for("READY=1", 15));
  CHECK(notify.received().find("STATUS=version 0.1.0, car car-5") != std::string::npos);
  notify.clear();
  CHECK(notify.wait_for("WATCHDOG=1", 3));
  CHECK(notify.wait_for("STATUS=sensor ok", 10));

  // Log rotation: move the file away, SIGHUP, and the agent writes a new one.
  CHECK(slurp(log).find("paxsense-agent: version 0.1.0") != std::string::npos);
  std::filesystem::rename(log, srv.dir() / "agent.log.1");
  agent.signal(SIGHUP);
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!std::filesystem::exists(log) && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(slurp(log).find("log file reopened") != std::string::npos);

  agent.signal(SIGTERM);
  notify.clear();
  CHECK(notify.wait_for("STOPPING=1", 10));
  const auto rc = agent.wait(10);
  REQUIRE(rc);
  CHECK(*rc == 0);
  CHECK(slurp(log).find("flushing and stopping") != std::string::npos);
}

TEST_CASE("agent --version, and --check-config on a good and a mistyped key pin", "[integration][agent]") {
  const auto dir = std::filesystem::temp_directory_path() / ("paxsense-agent-flags-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  auto run = [&](std::vector<std::string> args) {
    args.insert(args.begin(), PAXSENSE_AGENT_BIN);
    auto [rc, log] = run_to_end(args, (dir / "out.log").string());
    REQUIRE(rc);
    return std::make_pair(*rc, log);
  };
  auto [rc, out] = run({"--version"});
  CHECK(rc == 0);
  CHECK(out == std::string("paxsense-agent ") + paxsense::kVersion + "\n");

  json cfg{{"server_url", "https://127.0.0.1:8443"}, {"token", "t"}, {"car_id", "car-1"}, {"device_id", "dev-1"},
           {"spool_dir", (dir / "spool").string()}, {"source", {{"type", "simulator"}}},
           {"server_key_sha256", json::array({std::string(64, 'a'), std::string(64, 'B')})}};
  std::ofstream(dir / "good.json") << cfg.dump();
  std::tie(rc, out) = run({"--config", (dir / "good.json").string(), "--check-config"});
  CHECK(rc == 0);
  CHECK(out.find("config ok: car car-1") != std::string::npos);
  cfg["server_key_sha256"] = std::string(63, 'a');  // one digit short
  std::ofstream(dir / "bad.json") << cfg.dump();
  std::tie(rc, out) = run({"--config", (dir / "bad.json").string(), "--check-config"});
  CHECK(rc == 2);
  CHECK(out.find("'server_key_sha256' must be 64 hex digits") != std::string::npos);
  std::filesystem::remove_all(dir);
}
