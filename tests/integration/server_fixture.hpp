#pragma once
// A real paxsense-server on a free loopback port with a temporary database and a self-signed
// certificate, stopped (SIGTERM, then SIGKILL) and cleaned up when the fixture goes.

#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "common/net/http_client.hpp"
#include "integration/process.hpp"
#include "server/store/store.hpp"

namespace paxsense::testing {

class ServerFixture {
 public:
  // reuse_dir: start on an existing fixture's folder (database, certificate, admin key) — a
  // restart; that folder is then left for its owner to remove.
  explicit ServerFixture(const std::string& tag, std::vector<std::string> extra_flags = {},
                         const std::filesystem::path& reuse_dir = {});
  ~ServerFixture();
  std::string url() const { return "https://127.0.0.1:" + std::to_string(port_); }
  std::string ca_file() const { return (dir_ / "tls" / "cert.pem").string(); }
  const std::string& admin_key() const { return admin_key_; }
  const std::filesystem::path& dir() const { return dir_; }
  std::unique_ptr<net::HttpClient> client() const;
  Process& process() { return *proc_; }
  // Stops the server as its service manager would (SIGTERM) and REQUIREs it gone within 30 s:
  // before a restart on the same folder (reuse_dir).
  void stop();
  // Registers a car and a device; returns {device_id, token}.
  std::pair<std::string, std::string> provision(const std::string& car_id);

 private:
  std::filesystem::path dir_;
  int port_;
  std::string admin_key_;
  std::unique_ptr<Process> proc_;
  bool owns_dir_ = true;
};

// One series' value in a /metrics text: `series` as it stands before the value (a name, or a
// name with its labels); the series must be there (REQUIREd).
double metric_value(const std::string& metrics, const std::string& series);
// Polls done() every 50 ms until it holds or `limit` has passed; whether it held.
bool wait_until(std::chrono::milliseconds limit, const std::function<bool()>& done);
// A /metrics series of the server c talks to, polled until it reaches at_least or `limit` has
// passed: the last value read (work the server does after start, e.g. a sweep or a warm-up).
double wait_for_metric(net::HttpClient& c, const std::string& series, double at_least, std::chrono::milliseconds limit = std::chrono::seconds(30));

}  // namespace paxsense::testing
