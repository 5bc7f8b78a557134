// paxsense-agent as a systemd service: READY / WATCHDOG / STOPPING over a notify socket (the
// protocol systemd speaks, here with a socket of the test's own), and SIGHUP reopening the log
// file after rotation.
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "integration/process.hpp"
#include "integration/server_fixture.hpp"
#include "test_paths.hpp"

using namespace paxsense::testing;
using nlohmann::json;

namespace {
// Datagrams received on the notify socket until `want` appears or timeout_s passes.
bool wait_for(int fd, const std::string& want, double timeout_s, std::string* all) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    char buf[4096];
    const ssize_t n = ::recv(fd, buf, sizeof buf - 1, MSG_DONTWAIT);
    if (n > 0) {
      all->append(buf, static_cast<std::size_t>(n));
      all->push_back('\n');
      if (all->find(want) != std::string::npos) return true;
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  return all->find(want) != std::string::npos;
}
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
  const auto sock_path = srv.dir() / "notify.sock";
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  REQUIRE(fd >= 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, sock_path.c_str(), sizeof addr.sun_path - 1);
  REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0);
  {
    std::ofstream f(srv.dir() / "agent.json");
    f << json{{"server_url", srv.url()}, {"token", token}, {"ca_file", srv.ca_file()}, {"car_id", "car-5"}, {"device_id", dev},
              {"spool_dir", (srv.dir() / "spool").string()},
              {"source", {{"type", "simulator"}, {"seed", 5}, {"realtime", true}, {"time_scale", 20}}}}.dump();
  }
  const auto log = srv.dir() / "agent.log";
  ::setenv("NOTIFY_SOCKET", sock_path.c_str(), 1);
  ::setenv("WATCHDOG_USEC", "600000", 1);  // WatchdogSec=0.6: pings every 0.3 s
  Process agent({PAXSENSE_AGENT_BIN, "--config", (srv.dir() / "agent.json").string(), "--log-file", log.string()},
                (srv.dir() / "agent-stderr.log").string());
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");

  std::string got;
  CHECK(wait_for(fd, "READY=1", 15, &got));
  CHECK(got.find("STATUS=version 0.1.0, car car-5") != std::string::npos);
  got.clear();
  CHECK(wait_for(fd, "WATCHDOG=1", 3, &got));
  CHECK(wait_for(fd, "STATUS=sensor ok", 10, &got));

  // Log rotation: move the file away, SIGHUP, and the agent writes a new one.
  CHECK(slurp(log).find("paxsense-agent: version 0.1.0") != std::string::npos);
  std::filesystem::rename(log, srv.dir() / "agent.log.1");
  agent.signal(SIGHUP);
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!std::filesystem::exists(log) && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(slurp(log).find("log file reopened") != std::string::npos);

  agent.signal(SIGTERM);
  got.clear();
  CHECK(wait_for(fd, "STOPPING=1", 10, &got));
  const auto rc = agent.wait(10);
  REQUIRE(rc);
  CHECK(*rc == 0);
  CHECK(slurp(log).find("flushing and stopping") != std::string::npos);
  ::close(fd);
}
