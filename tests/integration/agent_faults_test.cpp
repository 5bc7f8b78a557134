// The agent against a misbehaving server: 500, 503 and 429 (with Retry-After), a connection
// cut after the server stored a batch but before its answer arrived, and the agent killed with
// SIGKILL mid-upload and restarted. After each, every summary the agent made reached the server
// exactly once (repeats are the server's duplicates, never double-counted).
//
// The server here is the project's HttpServer in this process with a scripted handler that
// decodes and dedups batches like the real one; a byte-level TCP proxy in front of it can cut a
// connection (TLS passes through it untouched).
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <span>
#include <thread>

#include "common/io/csv_log.hpp"
#include "common/db/sqlite.hpp"
#include "common/net/tls.hpp"
#include "common/sim/line_simulator.hpp"
#include "common/summary/codec.hpp"
#include "common/vehicle/car_class.hpp"
#include "integration/process.hpp"
#include "server/http/http_server.hpp"
#include "test_paths.hpp"

using namespace paxsense;
using namespace paxsense::testing;
using nlohmann::json;

namespace {
struct FaultServer {
  std::mutex mu;
  std::set<std::uint64_t> stored;
  std::int64_t duplicates = 0, requests = 0;
  std::vector<int> plan;             // status for request i (0: normal 200); past its end: 200
  std::atomic<bool> cut_next{false}; // the proxy drops the next response bytes and closes
  int cut_on = -1;                   // request index whose (stored) answer is cut
  int delay_ms = 0;
  // Heartbeats (POST /api/v1/heartbeat) are answered apart from the plan: their status (0: 200)
  // and what they carried.
  int heartbeat_status = 0;
  std::vector<server::Request> heartbeats;
  std::unique_ptr<server::HttpServer> http;
  std::thread thread;

  FaultServer(const tls::CertPaths& cert) {
    server::HttpServerOptions o;
    o.port = 0;
    o.threads = 1;
    o.cert_file = cert.cert_file;
    o.key_file = cert.key_file;
    http = std::make_unique<server::HttpServer>(o, [this](server::Request& r) { return handle(r); },
                                                [](const std::string&, const std::string&) { return std::size_t{1 << 20}; });
    thread = std::thread([this] { http->run(); });
  }
  ~FaultServer() {
    http->stop();
    thread.join();
  }
  // Waits, at most `limit`, until n heartbeats have come; whether they did.
  bool wait_heartbeats(std::size_t n, std::chrono::seconds limit) {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (std::chrono::steady_clock::now() < end) {
      {
        std::lock_guard l(mu);
        if (heartbeats.size() >= n) return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }
  server::Response handle(server::Request& r) {
    if (delay_ms) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    std::lock_guard l(mu);
    if (r.path == "/api/v1/heartbeat") {
      heartbeats.push_back(r);
      if (heartbeat_status) return server::error_response(heartbeat_status, "scripted", "scripted heartbeat answer");
      return server::json_response(200, {{"device_id", "dev-f"}});
    }
    const int i = static_cast<int>(requests++);
    const int status = i < static_cast<int>(plan.size()) ? plan[static_cast<std::size_t>(i)] : 0;
    if (status != 0) {
      server::Response res = server::error_response(status, "scripted", "scripted failure");
      if (status == 503 || status == 429) res.headers["Retry-After"] = "1";
      return res;
    }
    std::vector<PsdSummary> batch;
    try {
      batch = decode_batch(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(r.body.data()), r.body.size()), 500);
    } catch (const SummaryDecodeError& e) {  // as the real server answers a bad summary
      return server::error_response(400, std::string("bad_summary.") + to_string(e.code()), e.what());
    }
    json results = json::array();
    std::int64_t st = 0, dup = 0;
    for (const auto& s : batch) {
      const bool fresh = stored.insert(s.seq).second;
      (fresh ? st : dup)++;
      results.push_back({{"seq", s.seq}, {"status", fresh ? "stored" : "duplicate"}});
    }
    duplicates += dup;
    if (i == cut_on) cut_next = true;
    return server::json_response(200, {{"stored", st}, {"duplicates", dup}, {"results", results}});
  }
};

// Forwards TCP between the agent and the server; when the server sets cut_next, the next bytes
// from the server are dropped and both sides closed.
struct CutProxy {
  int listen_fd = -1;
  int port = 0;
  int target = 0;
  std::atomic<bool> stop{false};
  std::atomic<bool>* cut;
  std::thread thread;
  std::atomic<int> cuts{0};

  CutProxy(int target_port, std::atomic<bool>* cut_flag) : target(target_port), cut(cut_flag) {
    listen_fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(listen_fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
    ::listen(listen_fd, 16);
    socklen_t len = sizeof a;
    ::getsockname(listen_fd, reinterpret_cast<sockaddr*>(&a), &len);
    port = ntohs(a.sin_port);
    thread = std::thread([this] { loop(); });
  }
  ~CutProxy() {
    stop = true;
    ::shutdown(listen_fd, SHUT_RDWR);
    ::close(listen_fd);
    thread.join();
  }
  void loop() {
    std::vector<std::thread> conns;
    while (!stop) {
      pollfd p{listen_fd, POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      const int c = ::accept(listen_fd, nullptr, nullptr);
      if (c < 0) continue;
      conns.emplace_back([this, c] { pipe(c); });
    }
    for (auto& t : conns) t.join();
  }
  void pipe(int c) {
    const int s = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(static_cast<std::uint16_t>(target));
    if (::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      ::close(c);
      ::close(s);
      return;
    }
    char buf[16384];
    for (int rounds = 0; !stop && rounds < 100000; ++rounds) {
      pollfd p[2] = {{c, POLLIN, 0}, {s, POLLIN, 0}};
      if (::poll(p, 2, 100) < 0) break;
      if (p[0].revents & (POLLIN | POLLHUP)) {
        const ssize_t n = ::read(c, buf, sizeof buf);
        if (n <= 0 || ::write(s, buf, static_cast<std::size_t>(n)) != n) break;
      }
      if (p[1].revents & (POLLIN | POLLHUP)) {
        const ssize_t n = ::read(s, buf, sizeof buf);
        if (n <= 0) break;
        if (cut->exchange(false)) {  // the stored batch's answer never reaches the agent
          ++cuts;
          break;
        }
        if (::write(c, buf, static_cast<std::size_t>(n)) != n) break;
      }
    }
    ::close(c);
    ::close(s);
  }
};

std::string write_rides(const std::filesystem::path& dir) {
  sim::Line line;
  line.dwell_s = 15;
  for (int k = 0; k < 4; ++k) line.segments.push_back({900.0 + 200 * k, 4, static_cast<std::uint64_t>(k + 3), 55, 20 * k});
  sim::LineSimulator s(builtin_car_class("metro-zhou2009"), line, sim::SimOptions{});
  const std::string path = (dir / "rides.csv").string();
  std::ofstream out(path);
  write_csv_header(out, true, false);
  ImuSample x;
  while (s.next(&x)) write_csv_sample(out, x, true, false);
  return path;
}

// 10 s of a car standing still: a log with no ride in it.
std::string write_standstill(const std::filesystem::path& dir) {
  const std::string path = (dir / "standstill.csv").string();
  std::ofstream out(path);
  write_csv_header(out, true, false);
  ImuSample x;
  for (int i = 0; i < 1000; ++i) {
    x.time_s = i * 0.01;
    x.accel_g[2] = 1.0 + 1e-4 * ((i * 7919) % 13 - 6);
    write_csv_sample(out, x, true, false);
  }
  return path;
}

// The seqs an agent's log says it made (stored in its spool: "ride|interim summary seq N").
std::set<std::uint64_t> seqs_made(const std::string& log) {
  std::set<std::uint64_t> out;
  for (const std::string key : {"ride summary seq ", "interim summary seq "})
    for (std::size_t p = 0; (p = log.find(key, p)) != std::string::npos; ++p) out.insert(std::stoull(log.substr(p + key.size())));
  return out;
}

std::size_t summaries_made(const std::string& log) { return seqs_made(log).size(); }

struct World {
  std::filesystem::path dir = std::filesystem::temp_directory_path() / ("paxsense-faults-" + std::to_string(::getpid()));
  tls::CertPaths cert;
  std::string rides;
  World() {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    cert = tls::ensure_self_signed((dir / "tls").string());
    rides = write_rides(dir);
  }
  ~World() { std::filesystem::remove_all(dir); }
  std::string config(int port, const std::string& name, const std::string& replay = {}, const json& extra = json::object()) {
    const auto p = dir / (name + ".json");
    json j = json{{"server_url", "https://127.0.0.1:" + std::to_string(port)}, {"token", "t"}, {"ca_file", cert.cert_file},
                             {"car_id", "car-f"}, {"device_id", "dev-f"}, {"spool_dir", (dir / "spool").string()}, {"batch_size", 2},
                             {"backoff_initial_s", 0.05}, {"backoff_max_s", 0.3},
                             {"source", {{"type", "replay"}, {"file", replay.empty() ? rides : replay}, {"realtime", false}}}};
    j.update(extra);
    std::ofstream(p) << j.dump();
    return p.string();
  }
};
}  // namespace

TEST_CASE("agent faults: 500, 503, 429 and a cut answer; every summary exactly once", "[integration][agent][faults]") {
  World w;
  FaultServer srv(w.cert);
  srv.plan = {500, 503, 0, 429, 500};
  srv.cut_on = 2;  // the first batch that is stored loses its answer
  CutProxy proxy(srv.http->port(), &srv.cut_next);
  Process agent({PAXSENSE_AGENT_BIN, "--config", w.config(proxy.port, "faults"), "--exit-when-drained"}, (w.dir / "agent.log").string());
  const auto rc = agent.wait(120);
  INFO(agent.log());
  REQUIRE(rc == std::optional<int>(0));
  const std::size_t made = summaries_made(agent.log());
  REQUIRE(made >= 4);
  std::lock_guard l(srv.mu);
  CHECK(srv.stored.size() == made);
  CHECK(*srv.stored.begin() == 1);
  CHECK(*srv.stored.rbegin() == made);  // seqs 1..made, none missing
  CHECK(proxy.cuts == 1);
  CHECK(srv.duplicates >= 1);  // the cut batch came again and was recognised
  CHECK(agent.log().find("upload failed, will retry") != std::string::npos);
}

TEST_CASE("agent faults: SIGKILL mid-upload, restart: every summary exactly once", "[integration][agent][faults]") {
  World w;
  FaultServer srv(w.cert);
  srv.delay_ms = 150;  // slow answers: the kill lands while uploads are in flight
  std::set<std::uint64_t> made;
  {
    Process agent({PAXSENSE_AGENT_BIN, "--config", w.config(srv.http->port(), "kill"), "--exit-when-drained"}, (w.dir / "agent1.log").string());
    for (int i = 0; i < 200; ++i) {
      {
        std::lock_guard l(srv.mu);
        if (srv.requests >= 2) break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    agent.signal(SIGKILL);
    agent.wait(10);
    made = seqs_made(agent.log());
  }
  std::size_t before;
  {
    std::lock_guard l(srv.mu);
    before = srv.stored.size();
  }
  REQUIRE(made.size() >= 2);
  srv.delay_ms = 0;
  // Restarted on a log with no ride in it: it only drains what the killed agent spooled.
  Process again({PAXSENSE_AGENT_BIN, "--config", w.config(srv.http->port(), "kill", write_standstill(w.dir)), "--exit-when-drained"},
                (w.dir / "agent2.log").string());
  const auto rc = again.wait(120);
  INFO(again.log());
  REQUIRE(rc == std::optional<int>(0));
  std::lock_guard l(srv.mu);
  CHECK(before < made.size());  // the kill left summaries unsent…
  CHECK(srv.stored == made);    // …and after the restart every one made is there, once
}

TEST_CASE("agent faults: a full spool while the server is down; what could not be stored is counted", "[integration][agent][faults]") {
  World w;
  FaultServer srv(w.cert);
  srv.plan.assign(25, 500);  // down for the first 25 attempts (backoff 0.05-0.3 s)
  // Interim summaries every 2 s make ~100 summaries; a 20 KB spool holds only some of them.
  Process agent({PAXSENSE_AGENT_BIN, "--config", w.config(srv.http->port(), "full", {}, {{"interim_s", 2}, {"spool_max_mb", 0.02}}),
                 "--exit-when-drained"},
                (w.dir / "agent.log").string());
  const auto rc = agent.wait(120);
  const std::string log = agent.log();
  INFO(log);
  REQUIRE(rc == std::optional<int>(0));
  const std::set<std::uint64_t> made = seqs_made(log);
  std::set<std::uint64_t> lost;
  const std::string key = "cannot store summary seq ";
  for (std::size_t p = 0; (p = log.find(key, p)) != std::string::npos; ++p) lost.insert(std::stoull(log.substr(p + key.size())));
  const std::size_t refused = lost.size();
  CHECK(refused > 0);
  CHECK(log.find(std::to_string(refused) + " dropped") != std::string::npos);  // the final count says so
  std::lock_guard l(srv.mu);
  CHECK(srv.stored == made);                        // every stored summary arrived, once
  // Each seq from 1 up is either stored or counted as dropped, never both.
  std::set<std::uint64_t> all = made;
  all.insert(lost.begin(), lost.end());
  CHECK(all.size() == made.size() + refused);
  CHECK(*all.begin() == 1);
  CHECK(*all.rbegin() == all.size());
}

TEST_CASE("agent faults: a corrupt spool record is quarantined, the rest goes through", "[integration][agent][faults]") {
  World w;
  FaultServer srv(w.cert);
  srv.plan.assign(1000, 503);  // down: everything stays in the spool
  std::set<std::uint64_t> made;
  {
    Process agent({PAXSENSE_AGENT_BIN, "--config", w.config(srv.http->port(), "corrupt"), "--exit-when-drained"}, (w.dir / "a1.log").string());
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (seqs_made(agent.log()).size() < 4 && std::chrono::steady_clock::now() < end)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::this_thread::sleep_for(std::chrono::seconds(2));  // the replay finishes making its summaries
    agent.signal(SIGTERM);
    REQUIRE(agent.wait(15));
    made = seqs_made(agent.log());
  }
  REQUIRE(made.size() >= 3);
  {  // Flip bytes inside summary 2's stored wire bytes (its CRC no longer matches).
    db::Database d((w.dir / "spool" / "spool.db").string());
    std::vector<std::uint8_t> wire;
    {
      db::Statement q(d, "SELECT wire FROM records WHERE seq = 2");
      REQUIRE(q.step());
      wire = q.blob(0);
    }
    for (std::size_t i = 40; i < 60 && i < wire.size(); ++i) wire[i] ^= 0xA5;
    db::Statement s(d, "UPDATE records SET wire = ? WHERE seq = 2");
    s.bind_blob(1, wire.data(), wire.size()).run();
    REQUIRE(d.changes() == 1);
  }
  {
    std::lock_guard l(srv.mu);
    srv.plan.clear();
    srv.requests = 0;
  }
  Process again({PAXSENSE_AGENT_BIN, "--config", w.config(srv.http->port(), "corrupt", write_standstill(w.dir)), "--exit-when-drained"},
                (w.dir / "a2.log").string());
  const auto rc = again.wait(60);
  INFO(again.log());
  REQUIRE(rc == std::optional<int>(0));
  CHECK(again.log().find("1 quarantined") != std::string::npos);
  std::set<std::uint64_t> expect = made;
  expect.erase(2);
  std::lock_guard l(srv.mu);
  CHECK(srv.stored == expect);
}

TEST_CASE("agent heartbeats: health with nothing to upload; a server without the endpoint turns them off", "[integration][agent][health]") {
  World w;
  FaultServer srv(w.cert);
  // A log with no ride: nothing to upload, ever. The first heartbeat comes within a second of
  // the start (heartbeat_s 1), then one a second.
  const std::string cfg = w.config(srv.http->port(), "hb", write_standstill(w.dir), {{"heartbeat_s", 1}});
  {
    Process agent({PAXSENSE_AGENT_BIN, "--config", cfg}, (w.dir / "hb.log").string());
    srv.wait_heartbeats(3, std::chrono::seconds(30));
    agent.signal(SIGTERM);
    REQUIRE(agent.wait(15));
    INFO(agent.log());
    std::lock_guard l(srv.mu);
    REQUIRE(srv.heartbeats.size() >= 3);
    CHECK(srv.requests == 0);  // no upload: there was nothing to send
    const server::Request& h = srv.heartbeats.back();
    CHECK(h.method == "POST");
    CHECK(h.body.empty());
    CHECK(h.header("authorization") == "Bearer t");
    CHECK(h.header("x-paxsense-sensor") == "ended");  // the replayed log has run out
    CHECK(h.header("x-paxsense-spool-depth") == "0");
    CHECK(!h.header("x-paxsense-agent-version").empty());
    CHECK(!h.header("x-paxsense-clock-ms").empty());
  }
  // A server from before heartbeats answers 404: one try, a log line, and no more.
  srv.heartbeat_status = 404;
  {
    std::lock_guard l(srv.mu);
    srv.heartbeats.clear();
  }
  Process agent({PAXSENSE_AGENT_BIN, "--config", cfg}, (w.dir / "hb404.log").string());
  srv.wait_heartbeats(1, std::chrono::seconds(30));
  std::this_thread::sleep_for(std::chrono::milliseconds(3000));  // three more periods
  agent.signal(SIGTERM);
  REQUIRE(agent.wait(15));
  INFO(agent.log());
  std::lock_guard l(srv.mu);
  CHECK(srv.heartbeats.size() == 1);
  CHECK(agent.log().find("the server has no heartbeat endpoint (HTTP 404); heartbeats off") != std::string::npos);
}
