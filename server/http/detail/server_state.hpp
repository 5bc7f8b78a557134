#pragma once
// Internal to the HTTP front end (included only by http_server.cpp): the state every
// connection shares, and the set of live connections that stop() closes.

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/asio/steady_timer.hpp>
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <set>

#include "server/http/http_server.hpp"

namespace paxsense::server {

namespace detail {
inline std::chrono::milliseconds ms(double s) { return std::chrono::milliseconds(static_cast<long>(s * 1000)); }

// A live connection. close_if_idle(): an HTTP connection between requests closes; a websocket
// closes with 1001 (going away). Called from any thread; implementations post to their strand.
// It is called under the server's lock on every session in the set, and a session whose last
// owner is gone may be in its destructor, waiting on that lock to leave the set: such a session
// does nothing (weak_from_this().lock(), not shared_from_this(), which throws bad_weak_ptr —
// seen once as a server terminating on SIGINT).
class SessionBase {
 public:
  virtual ~SessionBase() = default;
  virtual void close_if_idle() = 0;
};
}  // namespace detail

struct HttpServer::Impl : std::enable_shared_from_this<HttpServer::Impl> {
  HttpServerOptions opt;
  RequestHandler handler;
  BodyLimitFn body_limit;
  AccessLogFn access_log;
  UpgradeHandler upgrade;
  boost::asio::io_context ioc;
  // The TLS context new connections take (reload_tls swaps it; a connection's SSL object holds
  // its own reference to the SSL_CTX it began with, so an old context outlives the swap as long
  // as its connections do).
  std::mutex ctx_mu;
  std::shared_ptr<boost::asio::ssl::context> ctx;
  std::shared_ptr<boost::asio::ssl::context> tls_context() {
    std::lock_guard l(ctx_mu);
    return ctx;
  }
  boost::asio::ip::tcp::acceptor acceptor{ioc};
  std::atomic<bool> stopping{false};
  std::mutex mu;
  std::set<detail::SessionBase*> sessions;
  std::optional<boost::asio::steady_timer> grace_timer;

  void add(detail::SessionBase* s) {
    std::lock_guard l(mu);
    sessions.insert(s);
  }
  void remove(detail::SessionBase* s) {
    std::lock_guard l(mu);
    sessions.erase(s);
    if (stopping && sessions.empty()) boost::asio::post(ioc, [self = shared_from_this()] { self->ioc.stop(); });
  }
  void accept();
  void begin_stop();
};

}  // namespace paxsense::server
