// A graceful stop while connections come and go: HTTP clients that connect, ask once and hang up,
// and websocket feed clients that subscribe and leave, all at the moment SIGTERM arrives. The
// server must close what is open, exit 0 and say so. (The race that once terminated the server on
// SIGINT — a session in its destructor while the stop walked the session set, a window of one lock
// hold — did not show in this test: 12 rounds with that fix reverted all passed. The test guards
// the stop itself: a hang on open websockets or a crash under churn fails it.)
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <csignal>
#include <string>
#include <thread>
#include <vector>

#include "common/net/http_client.hpp"
#include "common/net/ws_client.hpp"
#include "integration/server_fixture.hpp"

using namespace paxsense;
using namespace paxsense::testing;

TEST_CASE("SIGTERM amid connection churn stops the server cleanly", "[integration][shutdown]") {
  for (int round = 0; round < 3; ++round) {
    ServerFixture srv("churn" + std::to_string(round));
    net::HttpClientOptions o;
    o.base_url = srv.url();
    o.ca_file = srv.ca_file();
    o.connect_timeout_s = 5;
    o.request_timeout_s = 5;
    std::atomic<bool> stop{false};
    std::atomic<int> requests{0}, feeds{0};
    std::vector<std::thread> ts;
    for (int t = 0; t < 6; ++t)
      ts.emplace_back([&, t] {
        // Bounded: at most 2 000 connections per thread, and they end when the server goes.
        for (int i = 0; i < 2000 && !stop; ++i) {
          try {
            if (t < 4) {
              net::HttpClient c(o);  // a new connection each time, closed at the end of the scope
              if (c.get("/healthz").status == 200) ++requests;
            } else {
              net::WsClient ws(o, "/api/v1/feed?all=1&key=" + srv.admin_key());
              if (ws.read(1.0)) ++feeds;  // the snapshot
            }
          } catch (const net::HttpError&) {
            if (stop) break;  // refused or cut by the stop
          }
        }
      });
    // Let the churn run, then stop the server in the middle of it.
    for (int i = 0; i < 200 && (requests < 20 || feeds < 2); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    srv.process().signal(SIGTERM);
    const auto rc = srv.process().wait(20);
    stop = true;
    for (auto& th : ts) th.join();
    INFO("round " << round << ", " << requests << " requests and " << feeds << " feed snapshots before the stop\n" << srv.process().log());
    REQUIRE(rc);
    CHECK(*rc == 0);
    CHECK(srv.process().log().find("paxsense-server: stopped") != std::string::npos);
    CHECK(srv.process().log().find("terminate") == std::string::npos);
    CHECK(requests >= 20);
    CHECK(feeds >= 2);
  }
}

TEST_CASE("an idle keep-alive TLS client does not hold the stop for its grace period", "[integration][shutdown]") {
  // The client keeps its connection after one request and reads nothing more, as an agent between
  // uploads does. The stop used to wait for its TLS close_notify until the 5 s grace ran out; it
  // now cuts idle connections at once (well within 3 s on a loaded machine).
  ServerFixture srv("idle-tls");
  auto c = srv.client();
  REQUIRE(c->get("/healthz").status == 200);
  srv.process().signal(SIGTERM);
  const auto rc = srv.process().wait(3);
  INFO(srv.process().log());
  REQUIRE(rc);
  CHECK(*rc == 0);
  // The client finds the connection closed and a later request fails cleanly (nothing listens).
  CHECK_THROWS_AS(c->get("/healthz"), net::HttpError);
}

TEST_CASE("an idle websocket client that reads nothing does not hold the stop for its grace period", "[integration][shutdown]") {
  // The stop sends the close frame and waits half a second for the answer this client never
  // sends; it used to wait out the 5 s grace (well within 3 s now, on a loaded machine too).
  ServerFixture srv("idle-ws");
  net::HttpClientOptions o;
  o.base_url = srv.url();
  o.ca_file = srv.ca_file();
  net::WsClient ws(o, "/api/v1/feed?all=1&key=" + srv.admin_key());
  REQUIRE(ws.read(5.0));  // the snapshot; nothing is read after it
  const auto t0 = std::chrono::steady_clock::now();
  srv.process().signal(SIGTERM);
  const auto rc = srv.process().wait(10);
  INFO(srv.process().log());
  REQUIRE(rc);
  CHECK(*rc == 0);
  UNSCOPED_INFO("stopped after " << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s");
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(3));
}
