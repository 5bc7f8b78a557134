// The server process: start-up flags, its open-file limit, the process and version series in /metrics.
#include <sys/resource.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "common/util/time.hpp"
#include "common/util/version.hpp"
#include "integration/process.hpp"
#include "integration/server_fixture.hpp"
#include "test_paths.hpp"

using namespace paxsense;
using namespace paxsense::testing;

TEST_CASE("server start-up refuses bad flags with one line and a non-zero exit", "[integration][api]") {
  const auto dir = std::filesystem::temp_directory_path() / ("paxsense-flags-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  auto run = [&](std::vector<std::string> args) {
    args.insert(args.begin(), PAXSENSE_SERVER_BIN);
    auto [rc, log] = run_to_end(args, (dir / "out.log").string());
    REQUIRE(rc);
    return std::make_pair(*rc, log);
  };
  auto [rc1, log1] = run({"--bogus"});
  CHECK(rc1 == 2);
  CHECK(log1.find("unknown option '--bogus'") != std::string::npos);
  auto [rc2, log2] = run({"--tls-cert", (dir / "none.pem").string(), "--tls-key", (dir / "none.key").string(), "--db",
                          (dir / "a.db").string(), "--admin-key-file", (dir / "k").string(), "--listen", "127.0.0.1:0"});
  CHECK(rc2 == 1);
  CHECK(log2.find("does not exist") != std::string::npos);
  auto [rc3, log3] = run({"--insecure-http", "--listen", "127.0.0.1:99999", "--db", (dir / "a.db").string(), "--admin-key-file", (dir / "k").string()});
  CHECK(rc3 == 1);
  CHECK(log3.find("port must be") != std::string::npos);
  // A port in use.
  ServerFixture srv("inuse");
  auto [rc4, log4] = run({"--insecure-http", "--listen", srv.url().substr(8), "--db", (dir / "b.db").string(), "--admin-key-file",
                          (dir / "k2").string()});
  CHECK(rc4 == 1);
  CHECK(log4.find("Address already in use") != std::string::npos);
  auto [rc7, log7] = run({"--insecure-http", "--device-silent-after", "0", "--db", (dir / "c.db").string(), "--admin-key-file", (dir / "k3").string()});
  CHECK(rc7 == 2);
  CHECK(log7.find("--device-silent-after must be 1-2592000 seconds") != std::string::npos);
  auto [rc8, log8] = run({"--insecure-http", "--service-accel", "3", "--db", (dir / "d.db").string(), "--admin-key-file", (dir / "k4").string()});
  CHECK(rc8 == 2);
  CHECK(log8.find("--service-accel must be 0.3-2.0 m/s^2") != std::string::npos);
  auto [rc5, log5] = run({"--help"});
  CHECK(rc5 == 0);
  for (const char* flag : {"--listen", "--db", "--tls-cert", "--tls-key", "--self-signed", "--insecure-http", "--admin-key-file", "--web-root"})
    CHECK(log5.find(flag) != std::string::npos);
  auto [rc6, log6] = run({"--version"});
  CHECK(rc6 == 0);
  CHECK(log6 == std::string("paxsense-server ") + paxsense::kVersion + "\n");
  std::filesystem::remove_all(dir);
}

TEST_CASE("/metrics describes the server process and its version", "[integration][metrics]") {
  ServerFixture srv("process-metrics");
  auto c = srv.client();
  // Some CPU time: the kernel counts it in clock ticks (10 ms), which a fast machine's start-up
  // and 20 requests need not fill. Requests until the server has used a tick, bounded.
  std::string m;
  auto value = [&](const std::string& series) { return metric_value(m, series); };
  for (int round = 0; round < 200; ++round) {
    for (int i = 0; i < 20; ++i) REQUIRE(c->get("/healthz").status == 200);
    m = c->get("/metrics").body;
    if (value("process_cpu_seconds_total") > 0) break;
  }
  CHECK(m.find("\npaxsense_build_info{version=\"0.1.0\"} 1\n") != std::string::npos);
  CHECK(m.find("# TYPE process_cpu_seconds_total counter\n") != std::string::npos);
  CHECK(value("process_cpu_seconds_total") > 0);
  CHECK(value("process_resident_memory_bytes") > 4e6);
  CHECK(value("process_virtual_memory_bytes") >= value("process_resident_memory_bytes"));
  CHECK(value("process_open_fds") >= 4);  // stdio, the listening socket, the database
  CHECK(value("process_open_fds") <= value("process_max_fds"));
  CHECK(value("paxsense_http_threads") == 4.0 * std::max(1u, std::thread::hardware_concurrency()));  // the default
  const double now_s = static_cast<double>(paxsense::utc_now_ms()) / 1000;
  CHECK(value("process_start_time_seconds") <= now_s + 1);
  CHECK(value("process_start_time_seconds") > now_s - 120);
  CHECK(srv.process().log().find("paxsense-server: version 0.1.0, listening on https://127.0.0.1:") != std::string::npos);
}

TEST_CASE("/metrics gives the I/O threads an operator set", "[integration][metrics]") {
  ServerFixture srv("threads-metric", {"--threads", "3"});
  CHECK(metric_value(srv.client()->get("/metrics").body, "paxsense_http_threads") == 3);
}

TEST_CASE("the server raises its soft open-file limit to the hard one", "[integration][metrics]") {
  // A soft limit of 512 as a shell might give (the server inherits the test's limits).
  rlimit saved{};
  REQUIRE(::getrlimit(RLIMIT_NOFILE, &saved) == 0);
  if (saved.rlim_max <= 512) {
    WARN("the hard limit is at or below 512: nothing to raise");
    return;
  }
  rlimit low = saved;
  low.rlim_cur = 512;
  REQUIRE(::setrlimit(RLIMIT_NOFILE, &low) == 0);
  ServerFixture srv("nofile");
  REQUIRE(::setrlimit(RLIMIT_NOFILE, &saved) == 0);
  const std::string m = srv.client()->get("/metrics").body;
  const auto at = m.find("\nprocess_max_fds ");
  REQUIRE(at != std::string::npos);
  if (saved.rlim_max != RLIM_INFINITY) CHECK(std::stod(m.substr(at + 17)) == static_cast<double>(saved.rlim_max));
  CHECK(srv.process().log().find("open file limit raised from 512 to ") != std::string::npos);
}
