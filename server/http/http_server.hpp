#pragma once
// The HTTP(S) front end: accepts connections, parses requests with per-route body limits and
// timeouts, calls one request handler, writes responses, keeps connections alive.
//
// - TLS 1.2+ with the given certificate and key, or plain HTTP when tls is false; reload_tls()
//   reads the two files again for the connections that follow.
// - Timeouts: a request's header must arrive within idle_timeout_s of the connection becoming
//   idle (header_timeout_s once its first byte is in), its body within body_timeout_s; a slow
//   client is disconnected. Headers larger than header_limit get 431, bodies larger than the
//   route's limit 413 (answered before the body is read when Content-Length says so).
// - Threads: `threads` I/O threads (0 = hardware concurrency) run handlers synchronously, so a
//   handler must be thread-safe.
// - Graceful stop: stop() closes the listening socket, lets requests in flight finish and be
//   written, cuts idle keep-alive connections at once (without TLS's close_notify exchange, which
//   a client that reads nothing would hold until the grace ran out), and run() returns (at most
//   after grace_s).
// - Websockets: a GET with "Upgrade: websocket" goes to the upgrade handler instead (when one is
//   set), which refuses with a Response or accepts with callbacks (see WebSocketPeer). The
//   server pings an idle websocket every ws_idle_timeout_s / 2 and closes it when nothing (not
//   even a pong) arrived for ws_idle_timeout_s; stop() closes websockets with 1001 (going away)
//   and cuts those whose client has not answered the close within half a second.
// Construction binds the socket: a port in use or a bad certificate throws std::runtime_error
// with a one-line reason. Boost.Beast is confined to http_server.cpp.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <memory>
#include <string>

#include "server/http/message.hpp"

namespace paxsense::server {

struct HttpServerOptions {
  std::string address = "127.0.0.1";
  unsigned short port = 8443;   // 0: any free port (see HttpServer::port())
  int threads = 0;
  bool tls = true;
  std::string cert_file;
  std::string key_file;
  double idle_timeout_s = 60.0;
  double header_timeout_s = 10.0;
  double body_timeout_s = 30.0;
  std::size_t header_limit = 8 * 1024;
  double grace_s = 5.0;
  std::string server_name = "paxsense";
  double ws_idle_timeout_s = 30.0;
  std::size_t ws_message_limit = 16 * 1024;  // largest message a client may send
};

// One accepted websocket as the application sees it. Thread-safe, never blocks: send() queues a
// text message (written in order, one at a time); close() sends a close frame and ends it.
class WebSocketPeer {
 public:
  virtual ~WebSocketPeer() = default;
  virtual void send(std::shared_ptr<const std::string> text) = 0;
  virtual void close(std::uint16_t code, const std::string& reason) = 0;
  virtual const std::string& remote_address() const = 0;
};

// Callbacks of one websocket; they run one at a time for a connection and must not block.
struct WebSocketHandlers {
  std::function<void(const std::string& text)> on_message;
  std::function<void(std::size_t still_queued)> on_sent;  // after each message written
  std::function<void()> on_closed;                          // once, when the connection has ended
};

// The answer to an upgrade request: `refuse` set → that response is written and the connection
// closed; otherwise `accept` is called once the websocket handshake completed.
struct UpgradeDecision {
  std::optional<Response> refuse;
  std::function<WebSocketHandlers(std::shared_ptr<WebSocketPeer>)> accept;
};
using UpgradeHandler = std::function<UpgradeDecision(Request&)>;

using RequestHandler = std::function<Response(Request&)>;
// Body limit in bytes for a method and decoded path.
using BodyLimitFn = std::function<std::size_t(const std::string& method, const std::string& path)>;
// Called once per request after the response is written: request, response, seconds taken.
using AccessLogFn = std::function<void(const Request&, const Response&, double seconds)>;

class HttpServer {
 public:
  HttpServer(const HttpServerOptions& opt, RequestHandler handler, BodyLimitFn body_limit, AccessLogFn log = {},
             UpgradeHandler upgrade = {});
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  unsigned short port() const;
  // Serves until stop(); blocks the calling thread (which becomes one of the I/O threads).
  void run();
  // Thread- and signal-context-safe request to stop (it only posts work).
  void stop();
  // Reads the certificate and key files again (the same paths) for the connections accepted
  // from now on; connections already open keep the certificate they began with. Thread-safe.
  // On any failure (a file missing or malformed, a key that is not the certificate's, plain
  // HTTP) throws std::runtime_error with a one-line reason and keeps the current certificate.
  void reload_tls();
  // Whether the I/O threads take new work: a no-op posted to them ran within timeout_s (for a
  // watchdog; false while every thread has been stuck that long). Thread-safe.
  bool responsive(double timeout_s);

  struct Impl;  // implementation detail (sessions refer to it)

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace paxsense::server
