#include "integration/server_fixture.hpp"

#include <catch2/catch.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "server/metrics.hpp"
#include "test_paths.hpp"

namespace paxsense::testing {

ServerFixture::ServerFixture(const std::string& tag, std::vector<std::string> extra, const std::filesystem::path& reuse) {
  if (!reuse.empty()) {
    dir_ = reuse;
    owns_dir_ = false;
  } else {
    dir_ = std::filesystem::temp_directory_path() / ("paxsense-it-" + tag + "-" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  port_ = free_port();
  std::vector<std::string> argv{PAXSENSE_SERVER_BIN, "--listen", "127.0.0.1:" + std::to_string(port_), "--db",
                                (dir_ / "fleet.db").string(), "--self-signed", (dir_ / "tls").string(), "--admin-key-file",
                                (dir_ / "admin.key").string(), "--web-root", std::string(PAXSENSE_WEB_DIR)};
  argv.insert(argv.end(), extra.begin(), extra.end());
  proc_ = std::make_unique<Process>(argv, (dir_ / "server.log").string());
  // Ready when /healthz answers (bounded: 15 s).
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(15);
  while (true) {
    if (auto rc = proc_->wait(0)) FAIL("server exited with " << *rc << ": " << proc_->log());
    if (std::filesystem::exists(ca_file())) {
      try {
        if (client()->get("/healthz").status == 200) break;
      } catch (const net::HttpError&) {
      }
    }
    if (std::chrono::steady_clock::now() > end) FAIL("server did not become healthy: " << proc_->log());
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::ifstream k(dir_ / "admin.key");
  std::getline(k, admin_key_);
  REQUIRE(admin_key_.rfind("pxk_", 0) == 0);
}

ServerFixture::~ServerFixture() {
  proc_->signal(SIGTERM);
  if (!proc_->wait(10)) proc_->signal(SIGKILL);
  proc_->wait(5);
  std::error_code ec;
  if (owns_dir_) std::filesystem::remove_all(dir_, ec);
}

std::unique_ptr<net::HttpClient> ServerFixture::client() const {
  net::HttpClientOptions o;
  o.base_url = url();
  o.ca_file = ca_file();
  o.request_timeout_s = 20;
  return std::make_unique<net::HttpClient>(o);
}

std::pair<std::string, std::string> ServerFixture::provision(const std::string& car_id) {
  auto c = client();
  const std::map<std::string, std::string> auth{{"Authorization", "Bearer " + admin_key_}};
  auto r = c->request("POST", "/api/v1/cars", nlohmann::json{{"car_id", car_id}, {"label", "Car " + car_id}, {"car_class", "metro-zhou2009"}}.dump(),
                      "application/json", auth);
  REQUIRE(r.status == 201);
  r = c->request("POST", "/api/v1/cars/" + car_id + "/devices", "", "", auth);
  REQUIRE(r.status == 201);
  auto j = nlohmann::json::parse(r.body);
  return {j["device_id"], j["token"]};
}

void ServerFixture::stop() {
  proc_->signal(SIGTERM);
  REQUIRE(proc_->wait(30));
}

bool wait_until(std::chrono::milliseconds limit, const std::function<bool()>& done) {
  const auto end = std::chrono::steady_clock::now() + limit;
  for (;;) {
    if (done()) return true;
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

double wait_for_metric(net::HttpClient& c, const std::string& series, double at_least, std::chrono::milliseconds limit) {
  double v = 0;
  wait_until(limit, [&] { return (v = metric_value(c.get("/metrics").body, series)) >= at_least; });
  return v;
}

double metric_value(const std::string& metrics, const std::string& series) {
  const std::optional<double> v = server::sample_value(metrics, series);
  REQUIRE(v);
  return *v;
}

}  // namespace paxsense::testing
