#pragma once
// Benchmark support: a paxsense-server process as shipped (self-signed TLS, a temporary SQLite
// database, rate limits off so the load generator is not throttled), admin calls, process
// figures (CPU seconds, RSS), and real PSD summaries from the simulator and the agent pipeline.

#include <sys/types.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/net/http_client.hpp"
#include "common/summary/summary.hpp"

namespace paxsense::bench {

class BenchServer {
 public:
  BenchServer(const std::string& server_bin, const std::vector<std::string>& extra_flags);
  ~BenchServer();
  std::string url() const { return "https://127.0.0.1:" + std::to_string(port_); }
  std::string ca_file() const { return (dir_ / "tls" / "cert.pem").string(); }
  const std::string& admin_key() const { return admin_key_; }
  const std::filesystem::path& dir() const { return dir_; }
  net::HttpClientOptions client_options() const;
  // POST/PUT as admin; throws on a non-2xx answer. Returns the body.
  std::string admin(const std::string& method, const std::string& path, const std::string& json_body = {});
  // Registers a car with a device; returns {device_id, token}.
  std::pair<std::string, std::string> provision(const std::string& car_id);
  double cpu_seconds() const;  // user + system of the server process
  double rss_mib() const;
  pid_t pid() const { return pid_; }

 private:
  std::filesystem::path dir_;
  int port_ = 0;
  pid_t pid_ = -1;
  std::string admin_key_;
  std::unique_ptr<net::HttpClient> admin_client_;
};

// n final summaries of simulated rides of one car (metro-zhou2009), as the agent makes them.
std::vector<PsdSummary> simulated_summaries(std::size_t n, std::uint64_t seed);
// With interim_s > 0: up to n summaries as an agent with that interim period sends them, each
// ride's interim summaries (the ride so far every interim_s) and then its final one, whole rides
// only; every summary's ride_seq is its ride's index in the stream (0, 1, …).
std::vector<PsdSummary> simulated_stream(std::size_t n, std::uint64_t seed, double interim_s);

// When a device's ride `seq` starts: one ride every every_ms (the pool's longest ride and a
// stop), counted from the pool's first ride, so that each seq's ride is later than the one
// before it, as a real car's rides are.
struct RideClock {
  std::int64_t first_ms = 0, every_ms = 0;
  std::uint64_t rides = 0;  // the pool's rides (its ride_seqs 0 … rides − 1, simulated_stream)
  explicit RideClock(const std::vector<PsdSummary>& pool);
  std::int64_t start(std::uint64_t seq) const { return first_ms + static_cast<std::int64_t>(seq) * every_ms; }
  // The ride of the g-th summary a device sends from the pool, which it sends over and over in
  // order (pool[g % size]): the rides of the times through it before, and that summary's own.
  std::uint64_t ride(const std::vector<PsdSummary>& pool, std::uint64_t g) const {
    return g / pool.size() * rides + pool[g % pool.size()].ride_seq;
  }
};

// A free loopback TCP port.
int free_port();
double percentile(std::vector<double> v, double p);

// The benches' command lines: flags of the form `--name value`, each handed to set(name, value),
// which returns false for a name it does not know. Returns -1 to go on, or the exit code after
// printing the usage: 0 for --help (to stdout), 2 for an unknown flag or one without its value.
int parse_flags(int argc, char** argv, const char* usage, const std::function<bool(const std::string& name, const char* value)>& set);

}  // namespace paxsense::bench
