#include "server/http/http_server.hpp"

#include "common/util/log_line.hpp"
#include "server/http/detail/http_session.hpp"
#include "server/http/detail/server_state.hpp"

#include <boost/asio/dispatch.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <atomic>
#include <chrono>
#include <future>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <vector>

namespace paxsense::server {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace ssl = asio::ssl;
using tcp = asio::ip::tcp;

using detail::ms;
using detail::Session;
using detail::SessionBase;

namespace {

// A server TLS context (TLS 1.2 and later) with the certificate chain and key from PEM files;
// std::runtime_error with a one-line reason when either cannot be loaded or the key is not the
// certificate's.
std::shared_ptr<ssl::context> load_tls_context(const std::string& cert_file, const std::string& key_file) {
  auto ctx = std::make_shared<ssl::context>(ssl::context::tls_server);
  ctx->set_options(ssl::context::default_workarounds | ssl::context::no_sslv2 | ssl::context::no_sslv3 | ssl::context::no_tlsv1 |
                   ssl::context::no_tlsv1_1 | ssl::context::single_dh_use);
  beast::error_code ec;
  ctx->use_certificate_chain_file(cert_file, ec);
  if (ec) throw std::runtime_error("cannot load TLS certificate '" + cert_file + "': " + ec.message());
  ctx->use_private_key_file(key_file, ssl::context::pem, ec);
  if (ec) throw std::runtime_error("cannot load TLS key '" + key_file + "': " + ec.message());
  if (SSL_CTX_check_private_key(ctx->native_handle()) != 1)
    throw std::runtime_error("TLS key '" + key_file + "' is not the key of the certificate '" + cert_file + "'");
  return ctx;
}


}  // namespace

void HttpServer::Impl::accept() {
  acceptor.async_accept(asio::make_strand(ioc), [self = shared_from_this()](beast::error_code ec, tcp::socket sock) {
    if (self->stopping) return;
    if (!ec) {
      if (self->opt.tls)
        std::make_shared<Session<beast::ssl_stream<beast::tcp_stream>>>(self, std::move(sock), *self->tls_context())->start();
      else
        std::make_shared<Session<beast::tcp_stream>>(self, std::move(sock))->start();
    } else if (ec == asio::error::no_descriptors) {
      LogLine() << "warning: accept: " << ec.message();
    }
    self->accept();
  });
}

void HttpServer::reload_tls() {
  if (!impl_->opt.tls) throw std::runtime_error("the server speaks plain HTTP: there is no certificate to reload");
  auto next = load_tls_context(impl_->opt.cert_file, impl_->opt.key_file);
  std::lock_guard l(impl_->ctx_mu);
  impl_->ctx = std::move(next);
}

bool HttpServer::responsive(double timeout_s) {
  auto ran = std::make_shared<std::promise<void>>();
  auto done = ran->get_future();
  asio::post(impl_->ioc, [ran] { ran->set_value(); });
  return done.wait_for(std::chrono::duration<double>(timeout_s)) == std::future_status::ready;
}

void HttpServer::Impl::begin_stop() {
  if (stopping.exchange(true)) return;
  beast::error_code ec;
  acceptor.close(ec);
  std::vector<SessionBase*> snapshot;
  {
    std::lock_guard l(mu);
    snapshot.assign(sessions.begin(), sessions.end());
    for (SessionBase* s : snapshot) s->close_if_idle();
    if (sessions.empty()) {
      ioc.stop();
      return;
    }
  }
  grace_timer.emplace(ioc, ms(opt.grace_s));
  grace_timer->async_wait([self = shared_from_this()](beast::error_code) { self->ioc.stop(); });
}

HttpServer::HttpServer(const HttpServerOptions& opt, RequestHandler handler, BodyLimitFn body_limit, AccessLogFn log,
                       UpgradeHandler upgrade)
    : impl_(std::make_shared<Impl>()) {
  Impl& m = *impl_;
  m.upgrade = std::move(upgrade);
  m.opt = opt;
  m.handler = std::move(handler);
  m.body_limit = std::move(body_limit);
  m.access_log = std::move(log);
  if (opt.tls) m.ctx = load_tls_context(opt.cert_file, opt.key_file);
  beast::error_code ec;
  const auto addr = asio::ip::make_address(opt.address, ec);
  if (ec) throw std::runtime_error("bad listen address '" + opt.address + "'");
  tcp::endpoint ep(addr, opt.port);
  m.acceptor.open(ep.protocol(), ec);
  if (!ec) m.acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) m.acceptor.bind(ep, ec);
  if (ec) throw std::runtime_error("cannot listen on " + opt.address + ":" + std::to_string(opt.port) + ": " + ec.message());
  m.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("cannot listen: " + ec.message());
}

HttpServer::~HttpServer() = default;

unsigned short HttpServer::port() const {
  beast::error_code ec;
  return impl_->acceptor.local_endpoint(ec).port();
}

void HttpServer::run() {
  impl_->accept();
  int n = impl_->opt.threads > 0 ? impl_->opt.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  for (int i = 1; i < n; ++i) pool.emplace_back([this] { impl_->ioc.run(); });
  impl_->ioc.run();
  for (auto& t : pool) t.join();
}

void HttpServer::stop() {
  asio::post(impl_->ioc, [m = impl_] { m->begin_stop(); });
}

}  // namespace paxsense::server
