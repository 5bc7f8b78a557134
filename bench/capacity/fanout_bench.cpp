// Feed fan-out: C concurrent websocket clients (TLS) subscribed across T trains of a server as
// shipped; uploads to cars of those trains; time from each upload to its update arriving at
// every subscribed client (p50/p99), and server memory per idle client.
//   fanout_bench [--server build/server/paxsense-server] [--clients 5000] [--trains 50] [--uploads 20]
#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "bench/capacity/bench_server.hpp"
#include "common/summary/codec.hpp"

using namespace paxsense;
namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;

namespace {
struct Arrival {
  Clock::time_point at;
  std::string text;
};

struct Shared {
  asio::io_context ioc;
  asio::ssl::context ctx{asio::ssl::context::tls_client};
  tcp::endpoint ep;
  std::string key;
  std::atomic<int> connected{0}, failed{0}, snapshots{0};
  std::mutex mu;
  std::vector<Arrival> arrivals;  // car updates, raw (parsed after the run)
  int next = 0, total = 0, trains = 1;
  void launch();
};

class Client : public std::enable_shared_from_this<Client> {
 public:
  Client(Shared& s, int i) : s_(s), i_(i), ws_(asio::make_strand(s.ioc), s.ctx) {}
  void start() {
    beast::get_lowest_layer(ws_).expires_after(std::chrono::seconds(30));
    beast::get_lowest_layer(ws_).async_connect(s_.ep, [self = shared_from_this()](beast::error_code ec) {
      if (ec) return self->fail();
      self->ws_.next_layer().async_handshake(asio::ssl::stream_base::client, [self](beast::error_code e) {
        if (e) return self->fail();
        beast::get_lowest_layer(self->ws_).expires_never();
        self->ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::client));
        const std::string target = "/api/v1/feed?train=T" + std::to_string(self->i_ % self->s_.trains) + "&key=" + self->s_.key;
        self->ws_.async_handshake("127.0.0.1", target, [self](beast::error_code e2) {
          if (e2) return self->fail();
          self->s_.connected++;
          self->s_.launch();
          self->read();
        });
      });
    });
  }

 private:
  void fail() {
    s_.failed++;
    s_.launch();
  }
  void read() {
    ws_.async_read(buf_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return;
      const auto now = Clock::now();
      std::string t = beast::buffers_to_string(self->buf_.data());
      self->buf_.consume(self->buf_.size());
      if (t.find("\"type\":\"car\"") != std::string::npos) {
        std::lock_guard l(self->s_.mu);
        self->s_.arrivals.push_back({now, std::move(t)});
      } else if (t.find("\"type\":\"snapshot\"") != std::string::npos) {
        self->s_.snapshots++;
      }
      self->read();
    });
  }
  Shared& s_;
  int i_;
  websocket::stream<beast::ssl_stream<beast::tcp_stream>> ws_;
  beast::flat_buffer buf_;
};

// Keeps at most 200 handshakes in flight.
void Shared::launch() {
  std::lock_guard l(mu);
  if (next >= total) return;
  std::make_shared<Client>(*this, next++)->start();
}
}  // namespace

int main(int argc, char** argv) {
  const char* kUsage = "usage: fanout_bench [--server BIN] [--clients N] [--trains T] [--uploads U]";
  std::string bin = "build/server/paxsense-server";
  int clients = 5000, trains = 50, uploads = 20;
  if (const int rc = bench::parse_flags(argc, argv, kUsage, [&](const std::string& n, const char* v) {
    if (n == "--server") bin = v;
    else if (n == "--clients") clients = std::atoi(v);
    else if (n == "--trains") trains = std::atoi(v);
    else if (n == "--uploads") uploads = std::atoi(v);
    else return false;
    return true;
  }); rc >= 0)
    return rc;
  const auto pool = bench::simulated_summaries(10, 11);
  bench::BenchServer srv(bin, {});
  std::vector<std::pair<std::string, std::string>> devs;  // one car per train gets uploads
  for (int t = 0; t < trains; ++t) {
    devs.push_back(srv.provision("car-" + std::to_string(t)));
    srv.admin("PUT", "/api/v1/trains/T" + std::to_string(t), "{\"cars\":[\"car-" + std::to_string(t) + "\"]}");
  }
  const double rss0 = srv.rss_mib();
  Shared sh;
  sh.ctx.set_verify_mode(asio::ssl::verify_none);  // loopback, the server's own self-signed pair
  sh.ep = tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(std::stoi(srv.url().substr(srv.url().rfind(':') + 1))));
  sh.key = srv.admin_key();
  sh.total = clients;
  sh.trains = trains;
  const auto t_connect = Clock::now();
  for (int i = 0; i < 200; ++i) sh.launch();
  std::thread io([&] { sh.ioc.run(); });
  const auto deadline = Clock::now() + std::chrono::seconds(180);
  while (sh.connected + sh.failed < clients && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  while (sh.snapshots < sh.connected && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const double connect_s = std::chrono::duration<double>(Clock::now() - t_connect).count();
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const double rss1 = srv.rss_mib();
  std::printf("fan-out: %d websocket clients (TLS) over %d trains: %d connected, %d failed in %.1f s; server RSS %.1f -> %.1f MiB: %.1f KiB per idle client\n",
              clients, trains, sh.connected.load(), sh.failed.load(), connect_s, rss0, rss1,
              (rss1 - rss0) * 1024.0 / std::max(1, sh.connected.load()));

  // Uploads, one at a time, each to the car of one train (so ~clients/trains receivers each).
  std::map<std::string, std::pair<Clock::time_point, Clock::time_point>> sent;  // car → (request sent, 2xx)
  net::HttpClient up(srv.client_options());
  std::vector<std::uint64_t> seq(static_cast<std::size_t>(trains), 1);
  std::vector<double> from_2xx, from_send;
  for (int u = 0; u < uploads; ++u) {
    const int t = u % trains;
    PsdSummary s = pool[static_cast<std::size_t>(u) % pool.size()];
    s.device_id = devs[static_cast<std::size_t>(t)].first;
    s.car_id = "car-" + std::to_string(t);
    s.seq = seq[static_cast<std::size_t>(t)]++;
    s.ride_seq = static_cast<std::uint32_t>(s.seq);
    const auto w = encode_summary(s);
    {
      std::lock_guard l(sh.mu);
      sh.arrivals.clear();
    }
    const auto a = Clock::now();
    auto r = up.request("POST", "/api/v1/summaries", std::string(w.begin(), w.end()), kSummaryContentType,
                        {{"Authorization", "Bearer " + devs[static_cast<std::size_t>(t)].second}});
    const auto b = Clock::now();
    if (r.status != 200) std::printf("upload %d: HTTP %d\n", u, r.status);
    const int expect = clients / trains + (t < clients % trains ? 1 : 0);
    const auto wait_until = Clock::now() + std::chrono::seconds(10);
    while (Clock::now() < wait_until) {
      {
        std::lock_guard l(sh.mu);
        if (static_cast<int>(sh.arrivals.size()) >= expect) break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    std::lock_guard l(sh.mu);
    for (const auto& ar : sh.arrivals) {
      from_send.push_back(std::chrono::duration<double, std::milli>(ar.at - a).count());
      from_2xx.push_back(std::max(0.0, std::chrono::duration<double, std::milli>(ar.at - b).count()));
    }
    if (static_cast<int>(sh.arrivals.size()) < expect) std::printf("upload %d: %zu of %d updates arrived in 10 s\n", u, sh.arrivals.size(), expect);
  }
  std::size_t before_2xx = 0;
  for (std::size_t i = 0; i < from_2xx.size(); ++i) before_2xx += from_2xx[i] == 0.0;
  std::printf("update latency over %zu deliveries (%d uploads): from the upload's 2xx p50 %.1f ms, p99 %.1f ms, max %.1f ms "
              "(%zu arrived before the 2xx); from the request sent p50 %.1f ms, p99 %.1f ms\n",
              from_2xx.size(), uploads, bench::percentile(from_2xx, 50), bench::percentile(from_2xx, 99), bench::percentile(from_2xx, 100),
              before_2xx, bench::percentile(from_send, 50), bench::percentile(from_send, 99));
  sh.ioc.stop();
  io.join();
  return 0;
}
