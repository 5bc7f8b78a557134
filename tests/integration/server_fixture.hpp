#pragma once
// A real paxsense-server on a free loopback port with a temporary database and a self-signed
// certificate, stopped (SIGTERM, then SIGKILL) and cleaned up when the fixture goes.

#include <filesystem>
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

}  // namespace paxsense::testing
