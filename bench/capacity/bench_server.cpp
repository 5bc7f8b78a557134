#include "bench/capacity/bench_server.hpp"

#include <cstdio>

#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "common/sim/line.hpp"
#include "common/sim/line_simulator.hpp"
#include "common/summary/ride_summarizer.hpp"
#include "common/vehicle/car_class.hpp"

extern char** environ;

namespace paxsense::bench {

int free_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(s);
  return ntohs(a.sin_port);
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(p / 100.0 * static_cast<double>(v.size())));
  return v[i];
}

BenchServer::BenchServer(const std::string& bin, const std::vector<std::string>& extra) {
  dir_ = std::filesystem::temp_directory_path() / ("paxsense-bench-" + std::to_string(::getpid()) + "-" + std::to_string(free_port()));
  std::filesystem::create_directories(dir_);
  port_ = free_port();
  std::vector<std::string> argv{bin, "--listen", "127.0.0.1:" + std::to_string(port_), "--db", (dir_ / "fleet.db").string(),
                                "--self-signed", (dir_ / "tls").string(), "--admin-key-file", (dir_ / "admin.key").string(),
                                "--rate-limit-per-address", "0", "--rate-limit-per-token", "0"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  const std::string log = (dir_ / "server.log").string();
  posix_spawn_file_actions_addopen(&fa, 2, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  if (posix_spawn(&pid_, args[0], &fa, nullptr, args.data(), environ) != 0) throw std::runtime_error("cannot start " + bin);
  posix_spawn_file_actions_destroy(&fa);
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (true) {
    if (std::filesystem::exists(ca_file()) && std::filesystem::exists(dir_ / "admin.key")) {
      try {
        net::HttpClient c(client_options());
        if (c.get("/healthz").status == 200) break;
      } catch (const std::exception&) {
      }
    }
    if (std::chrono::steady_clock::now() > end) throw std::runtime_error("server did not start; see " + log);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::ifstream k(dir_ / "admin.key");
  std::getline(k, admin_key_);
  admin_client_ = std::make_unique<net::HttpClient>(client_options());
}

BenchServer::~BenchServer() {
  if (pid_ > 0) {
    ::kill(pid_, SIGTERM);
    int st = 0;
    for (int i = 0; i < 200 && ::waitpid(pid_, &st, WNOHANG) == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (::waitpid(pid_, &st, WNOHANG) == 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, &st, 0);
    }
  }
  std::error_code ec;
  std::filesystem::remove_all(dir_, ec);
}

net::HttpClientOptions BenchServer::client_options() const {
  net::HttpClientOptions o;
  o.base_url = url();
  o.ca_file = ca_file();
  o.request_timeout_s = 60;
  return o;
}

std::string BenchServer::admin(const std::string& method, const std::string& path, const std::string& body) {
  auto r = admin_client_->request(method, path, body, body.empty() ? "" : "application/json", {{"Authorization", "Bearer " + admin_key_}});
  if (r.status / 100 != 2) throw std::runtime_error(method + " " + path + ": " + std::to_string(r.status) + " " + r.body);
  return r.body;
}

std::pair<std::string, std::string> BenchServer::provision(const std::string& car_id) {
  admin("POST", "/api/v1/cars", nlohmann::json{{"car_id", car_id}, {"label", car_id}, {"car_class", "metro-zhou2009"}}.dump());
  auto j = nlohmann::json::parse(admin("POST", "/api/v1/cars/" + car_id + "/devices"));
  return {j["device_id"], j["token"]};
}

namespace {
double proc_field(pid_t pid, bool cpu) {
  if (cpu) {
    std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
    std::string s((std::istreambuf_iterator<char>(f)), {});
    std::istringstream in(s.substr(s.rfind(')') + 2));
    std::string x;
    double ut = 0, st = 0;
    for (int i = 3; i <= 15; ++i) {
      in >> x;
      if (i == 14) ut = std::stod(x);
      if (i == 15) st = std::stod(x);
    }
    return (ut + st) / static_cast<double>(::sysconf(_SC_CLK_TCK));
  }
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return 0;
}
}  // namespace

double BenchServer::cpu_seconds() const { return proc_field(pid_, true); }
double BenchServer::rss_mib() const { return proc_field(pid_, false); }

int parse_flags(int argc, char** argv, const char* usage, const std::function<bool(const std::string& name, const char* value)>& set) {
  for (int i = 1; i < argc; i += 2) {
    const std::string name = argv[i];
    if (name == "--help" || name == "-h") {
      std::printf("%s\n", usage);
      return 0;
    }
    if (i + 1 == argc) {
      std::fprintf(stderr, "%s: %s needs a value\n%s\n", argv[0], argv[i], usage);
      return 2;
    }
    if (!set(name, argv[i + 1])) {
      std::fprintf(stderr, "%s: unknown flag %s\n%s\n", argv[0], argv[i], usage);
      return 2;
    }
  }
  return -1;
}

RideClock::RideClock(const std::vector<PsdSummary>& pool) {
  if (!pool.empty()) first_ms = pool.front().ride_start_ms;
  for (const PsdSummary& p : pool) every_ms = std::max(every_ms, p.ride_end_ms - p.ride_start_ms + 30000);
  for (const PsdSummary& p : pool) rides = std::max<std::uint64_t>(rides, std::uint64_t{p.ride_seq} + 1);
}

std::vector<PsdSummary> simulated_summaries(std::size_t n, std::uint64_t seed) { return simulated_stream(n, seed, 0); }

std::vector<PsdSummary> simulated_stream(std::size_t n, std::uint64_t seed, double interim_s) {
  const CarClass car = builtin_car_class("metro-zhou2009");
  std::vector<PsdSummary> out, ride;  // ride: the interim summaries of the ride going on
  std::uint32_t rides = 0;
  for (std::uint64_t k = 0; out.size() < n && k < 20; ++k) {
    const sim::Line line = sim::random_line(seed + k, static_cast<int>(n), car.rated_capacity());
    sim::LineSimulator s(car, line, sim::SimOptions{});
    SummarizerOptions o;
    o.epoch_ms = 1796000000000;
    o.interim_every_s = interim_s;
    ride.clear();
    RideSummarizer rs(o, [&](const RideOutput& r) {
      ride.push_back(r.summary);
      if (!r.summary.final) return;
      if (out.size() + ride.size() <= n) {
        for (PsdSummary& p : ride) p.ride_seq = rides, out.push_back(std::move(p));
        ++rides;
      }
      ride.clear();
    });
    ImuSample x;
    while (s.next(&x)) rs.push(x);
    rs.finish();
  }
  if (out.empty()) throw std::runtime_error("the simulator produced no rides");
  return out;
}

}  // namespace paxsense::bench
