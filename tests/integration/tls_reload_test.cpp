// The server's certificate renewed without a restart: SIGHUP reads the certificate and key files
// again for new connections, while connections already open (an agent's keep-alive upload
// connection, a signage board's websocket) go on with the certificate they began with. A reload
// that cannot be used (a malformed file, a key that is not the certificate's) keeps the served
// certificate. And the clients' public-key pins: one of a list must match.
#include <catch2/catch.hpp>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "common/net/http_client.hpp"
#include "common/net/tls.hpp"
#include "common/net/ws_client.hpp"
#include "integration/server_fixture.hpp"

using namespace paxsense;
using namespace paxsense::testing;
namespace fs = std::filesystem;

namespace {

net::HttpClientOptions options_for(const ServerFixture& srv, const std::string& ca_file) {
  net::HttpClientOptions o;
  o.base_url = srv.url();
  o.ca_file = ca_file;
  o.connect_timeout_s = 5;
  o.request_timeout_s = 10;
  return o;
}

// A status from a new connection that trusts only ca_file; 0 when the TLS handshake (or anything
// before the answer) failed.
int fresh_status(const ServerFixture& srv, const std::string& ca_file, const std::string& path = "/healthz") {
  try {
    net::HttpClient c(options_for(srv, ca_file));
    return c.get(path).status;
  } catch (const net::HttpError&) {
    return 0;
  }
}

// Waits (at most 10 s) until the server's log holds `text` `count` times.
bool log_has(ServerFixture& srv, const std::string& text, int count = 1) {
  return wait_until(std::chrono::seconds(10), [&] {
    const std::string log = srv.process().log();
    int n = 0;
    for (auto at = log.find(text); at != std::string::npos; at = log.find(text, at + 1)) ++n;
    return n >= count;
  });
}

// Copies a certificate/key pair over the served files, key first (as a renewal tool would).
void install(const tls::CertPaths& from, const ServerFixture& srv) {
  const fs::path dir = srv.dir() / "tls";
  fs::copy_file(from.key_file, dir / "key.pem", fs::copy_options::overwrite_existing);
  fs::copy_file(from.cert_file, dir / "cert.pem", fs::copy_options::overwrite_existing);
}

}  // namespace

TEST_CASE("SIGHUP serves a renewed certificate to new connections and keeps open ones", "[integration][tls]") {
  ServerFixture srv("tls-reload", {"--feed-heartbeat", "0.5"});
  const std::string old_ca = (srv.dir() / "old-cert.pem").string();
  fs::copy_file(srv.ca_file(), old_ca);
  const auto old_info = tls::certificate_info(old_ca);
  const auto renewed = tls::ensure_self_signed((srv.dir() / "renewed").string(), 20);
  const auto new_info = tls::certificate_info(renewed.cert_file);
  REQUIRE(new_info.public_key_sha256 != old_info.public_key_sha256);

  // Connections opened on the old certificate: a keep-alive HTTP client and a feed websocket.
  net::HttpClient keep(options_for(srv, old_ca));
  REQUIRE(keep.get("/healthz").status == 200);
  net::WsClient board(options_for(srv, old_ca), "/api/v1/feed?all=1&key=" + srv.admin_key());
  REQUIRE(board.read(5));  // the snapshot
  CHECK(srv.process().log().find("public key sha256 " + old_info.public_key_sha256) != std::string::npos);

  install(renewed, srv);
  srv.process().signal(SIGHUP);
  REQUIRE(log_has(srv, "TLS certificate reloaded from"));
  INFO(srv.process().log());
  CHECK(srv.process().log().find("public key sha256 " + new_info.public_key_sha256) != std::string::npos);
  // A certificate with 20 days left (19 once a second has passed) is warned of.
  const std::string log = srv.process().log();
  CHECK((log.find("expires in 20 days") != std::string::npos || log.find("expires in 19 days") != std::string::npos));

  // New connections get the renewed certificate: a client trusting only the old one fails.
  CHECK(fresh_status(srv, renewed.cert_file) == 200);
  CHECK(fresh_status(srv, old_ca) == 0);
  // The open ones carry on. (The keep-alive client would reconnect on a closed connection, and
  // with the old certificate its new handshake would fail.)
  CHECK(keep.get("/healthz").status == 200);
  bool board_alive = false;
  for (int i = 0; i < 10 && !board_alive; ++i) board_alive = board.read(2).has_value();  // heartbeats every 0.5 s
  CHECK(board_alive);
  CHECK(board.is_open());

  net::HttpClient admin(options_for(srv, renewed.cert_file));
  const auto m = admin.get("/metrics", {{"Authorization", "Bearer " + srv.admin_key()}});
  REQUIRE(m.status == 200);
  CHECK(metric_value(m.body, "paxsense_tls_certificate_expiry_timestamp_seconds") == static_cast<double>(new_info.not_after_s));
  CHECK(metric_value(m.body, "paxsense_tls_reloads_total") == 1);
  CHECK(metric_value(m.body, "paxsense_tls_reload_failures_total") == 0);
}

TEST_CASE("a reload it cannot use keeps the served certificate", "[integration][tls]") {
  ServerFixture srv("tls-refused");
  const std::string ca = (srv.dir() / "served-cert.pem").string();
  fs::copy_file(srv.ca_file(), ca);
  const auto served = tls::certificate_info(ca);
  const fs::path dir = srv.dir() / "tls";
  const std::string key_backup = (srv.dir() / "served-key.pem").string();
  fs::copy_file(dir / "key.pem", key_backup);

  // A truncated certificate file.
  { std::ofstream(dir / "cert.pem", std::ios::trunc) << "-----BEGIN CERTIFICATE-----\nMIIB\n"; }
  srv.process().signal(SIGHUP);
  REQUIRE(log_has(srv, "TLS reload failed, the current certificate stays: cannot load TLS certificate"));
  CHECK(fresh_status(srv, ca) == 200);

  // The right certificate with another pair's key: renewal half done.
  const auto other = tls::ensure_self_signed((srv.dir() / "other").string());
  fs::copy_file(ca, dir / "cert.pem", fs::copy_options::overwrite_existing);
  fs::copy_file(other.key_file, dir / "key.pem", fs::copy_options::overwrite_existing);
  srv.process().signal(SIGHUP);
  REQUIRE(log_has(srv, "TLS reload failed", 2));
  INFO(srv.process().log());
  CHECK(fresh_status(srv, ca) == 200);
  CHECK(fresh_status(srv, other.cert_file) == 0);

  // Put back, the files load again.
  fs::copy_file(key_backup, dir / "key.pem", fs::copy_options::overwrite_existing);
  srv.process().signal(SIGHUP);
  REQUIRE(log_has(srv, "TLS certificate reloaded from"));
  CHECK(fresh_status(srv, ca) == 200);

  net::HttpClient admin(options_for(srv, ca));
  const auto m = admin.get("/metrics", {{"Authorization", "Bearer " + srv.admin_key()}});
  CHECK(metric_value(m.body, "paxsense_tls_reload_failures_total") == 2);
  CHECK(metric_value(m.body, "paxsense_tls_reloads_total") == 1);
  CHECK(metric_value(m.body, "paxsense_tls_certificate_expiry_timestamp_seconds") == static_cast<double>(served.not_after_s));
  // The server is still the one it was: it stops cleanly.
  srv.process().signal(SIGTERM);
  const auto rc = srv.process().wait(10);
  REQUIRE(rc);
  CHECK(*rc == 0);
}

TEST_CASE("a pinned client accepts the server's key when one of its pins matches", "[integration][tls]") {
  ServerFixture srv("tls-pins");
  const std::string served = tls::public_key_sha256_of_pem(srv.ca_file());
  const std::string other(64, 'a');
  auto status_with = [&](std::vector<std::string> pins, std::string* error) {
    auto o = options_for(srv, srv.ca_file());
    o.pin_sha256 = std::move(pins);
    try {
      net::HttpClient c(o);
      return c.get("/healthz").status;
    } catch (const net::HttpError& e) {
      *error = e.what();
      return 0;
    }
  };
  std::string error;
  CHECK(status_with({served}, &error) == 200);
  CHECK(status_with({other, served}, &error) == 200);  // the next key listed before the current one
  CHECK(status_with({other}, &error) == 0);
  CHECK(error.find("matches no pinned SHA-256") != std::string::npos);
  CHECK(error.find(served) != std::string::npos);  // the message names the key the server has
}

TEST_CASE("a client's CA file that gains the renewed certificate is read again at its next connection", "[integration][tls]") {
  ServerFixture srv("tls-ca-file");
  const std::string ca = (srv.dir() / "client-ca.pem").string();
  fs::copy_file(srv.ca_file(), ca);
  net::HttpClient client(options_for(srv, ca));  // as an agent's uploader: one client for its whole run
  REQUIRE(client.get("/healthz").status == 200);

  const auto renewed = tls::ensure_self_signed((srv.dir() / "renewed").string());
  install(renewed, srv);
  srv.process().signal(SIGHUP);
  REQUIRE(log_has(srv, "TLS certificate reloaded from"));
  client.close();  // the next request makes a new connection
  CHECK_THROWS_AS(client.get("/healthz"), net::HttpError);  // the renewed certificate is not in the CA file yet

  // The bundle on the car gains the renewed certificate beside the old one.
  {
    std::ofstream out(ca, std::ios::app);
    std::ifstream b(renewed.cert_file);
    out << b.rdbuf();
  }
  CHECK(client.get("/healthz").status == 200);
}
