// The server's access log: one whole line per request, whatever its path or its neighbours.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "integration/server_fixture.hpp"

using namespace paxsense;
using namespace paxsense::testing;

TEST_CASE("the access log keeps every request's line whole under concurrent requests", "[integration][api]") {
  // Eight clients, 60 requests each at once; each request must leave exactly one well-formed
  // key=value line (the server's I/O threads write them concurrently).
  ServerFixture srv("accesslog");
  constexpr int kClients = 8, kRequests = 60;
  const auto count_health = [](const std::string& text) {
    int n = 0;
    for (auto at = text.find("path=/healthz"); at != std::string::npos; at = text.find("path=/healthz", at + 1)) ++n;
    return n;
  };
  // The fixture's readiness checks, counted once their lines are written (after the responses,
  // as below: counted at once, the last probe's line could land later and count as a client's).
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const int probes = count_health(srv.process().log());
  std::vector<std::thread> ts;
  std::atomic<int> ok{0};
  for (int t = 0; t < kClients; ++t)
    ts.emplace_back([&srv, &ok, t] {
      auto c = srv.client();
      for (int i = 0; i < kRequests; ++i)
        if (c->get("/healthz?client=" + std::to_string(t)).status == 200) ++ok;
    });
  for (auto& th : ts) th.join();
  REQUIRE(ok == kClients * kRequests);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the last lines are written after the responses
  const std::regex line(R"(ts=\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z remote=127\.0\.0\.1 method=GET path=/healthz route=\S+ status=200 bytes=\d+ us=\d+ who=-)");
  const std::regex server_line(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z paxsense-server: .+)");
  std::istringstream log(srv.process().log());
  int health = 0, malformed = 0;
  for (std::string l; std::getline(log, l);) {
    if (std::regex_match(l, server_line)) continue;  // start-up lines
    if (std::regex_match(l, line)) ++health;
    else if (l.find("path=/healthz") != std::string::npos || l.rfind("ts=", 0) != 0) ++malformed, UNSCOPED_INFO("malformed: " << l);
  }
  CHECK(malformed == 0);
  CHECK(health == probes + kClients * kRequests);

  // A path a client chose cannot write a line of its own or split a field: "%0A" decodes to a
  // newline and "%20" to a space, and the log keeps both percent-encoded in one path= field.
  auto c = srv.client();
  CHECK(c->get("/x%0Ats=2026-01-01T00:00:00.000Z%20remote=6.6.6.6%20forged=1").status == 404);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const std::string after = srv.process().log();
  CHECK(after.find("\nts=2026-01-01T00:00:00.000Z") == std::string::npos);
  CHECK(after.find(" path=/x%0Ats=2026-01-01T00:00:00.000Z%20remote=6.6.6.6%20forged=1 route=(static) status=404 ") != std::string::npos);
}
