// paxsense-server as a systemd Type=notify service: READY once it listens, WATCHDOG pings while
// its I/O threads take work, RELOADING and READY around a certificate reload (SIGHUP), STOPPING
// on SIGTERM; over a notify socket of the test's own (the protocol systemd speaks).
#include <catch2/catch.hpp>
#include <csignal>
#include <cstdlib>
#include <memory>

#include "integration/notify_socket.hpp"
#include "integration/server_fixture.hpp"

using namespace paxsense::testing;

TEST_CASE("server under systemd: ready, watchdog pings, reloading, stopping", "[integration][systemd]") {
  const auto dir = std::filesystem::temp_directory_path() / ("paxsense-it-notify-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  NotifySocket notify(dir / "notify.sock");
  ::setenv("NOTIFY_SOCKET", notify.path().c_str(), 1);
  ::setenv("WATCHDOG_USEC", "600000", 1);  // WatchdogSec=0.6: pings every 0.3 s
  auto srv = std::make_unique<ServerFixture>("server-daemon");
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");

  CHECK(notify.wait_for("READY=1", 10));
  CHECK(notify.received().find("STATUS=serving; 0 feed clients, 0 summaries stored") != std::string::npos);
  notify.clear();
  CHECK(notify.wait_for("WATCHDOG=1", 3));
  notify.clear();
  CHECK(notify.wait_for("WATCHDOG=1", 3));  // and again: pings, not one message

  notify.clear();
  srv->process().signal(SIGHUP);
  CHECK(notify.wait_for("RELOADING=1", 5));
  CHECK(notify.wait_for("READY=1", 5));
  CHECK(notify.received().find("RELOADING=1") < notify.received().find("READY=1"));

  notify.clear();
  srv->process().signal(SIGTERM);
  CHECK(notify.wait_for("STOPPING=1", 5));
  const auto rc = srv->process().wait(10);
  REQUIRE(rc);
  CHECK(*rc == 0);
  srv.reset();
  std::filesystem::remove_all(dir);
}
