#include "common/net/ws_client.hpp"

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <chrono>
#include <variant>

namespace paxsense::net {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace ssl = asio::ssl;
using tcp = asio::ip::tcp;

namespace {
std::chrono::milliseconds ms(double s) { return std::chrono::milliseconds(static_cast<long>(s * 1000)); }
constexpr const char* kRefused = "websocket upgrade refused: HTTP ";
}  // namespace

struct WsClient::Impl {
  asio::io_context ioc;
  ssl::context ctx{ssl::context::tls_client};
  using Plain = websocket::stream<beast::tcp_stream>;
  using Tls = websocket::stream<beast::ssl_stream<beast::tcp_stream>>;
  std::variant<std::monostate, Plain, Tls> ws;
  beast::flat_buffer buffer;
  bool open = false;
  bool reading = false, read_done = false;
  beast::error_code read_ec;
  std::uint16_t code = 0;
  std::string reason;

  // Runs the posted operation until done or timeout; throws HttpError on timeout.
  template <class Stream, class Op>
  void run(Stream& s, double timeout_s, const char* what, Op&& op) {
    bool done = false;
    beast::error_code ec;
    op(s, [&](beast::error_code e) {
      ec = e;
      done = true;
    });
    const auto until = std::chrono::steady_clock::now() + ms(timeout_s);
    ioc.restart();
    while (!done && std::chrono::steady_clock::now() < until) ioc.run_one_until(until);
    if (!done) {
      open = false;
      beast::get_lowest_layer(s).close();
      ioc.restart();
      ioc.run_for(std::chrono::milliseconds(200));
      throw HttpError(std::string(what) + ": timed out");
    }
    if (ec) throw beast::system_error(ec);
  }
};

WsClient::WsClient(const HttpClientOptions& opt, const std::string& target, const std::map<std::string, std::string>& headers)
    : impl_(std::make_unique<Impl>()) {
  const ParsedUrl u = parse_url(opt.base_url);
  Impl& m = *impl_;
  auto setup = [&](auto& ws) {
    auto& tcp_layer = beast::get_lowest_layer(ws);
    tcp::resolver res(m.ioc);
    beast::error_code ec;
    const auto eps = res.resolve(u.host, u.port, ec);
    if (ec) throw HttpError("cannot resolve " + u.host + ": " + ec.message());
    tcp_layer.expires_after(ms(opt.connect_timeout_s));
    m.run(ws, opt.connect_timeout_s + 1, "connect", [&](auto& s, auto done) {
      beast::get_lowest_layer(s).async_connect(eps, [done](beast::error_code e, const tcp::endpoint&) { done(e); });
    });
    if constexpr (std::is_same_v<std::decay_t<decltype(ws)>, Impl::Tls>) {
      if (!SSL_set_tlsext_host_name(ws.next_layer().native_handle(), u.host.c_str())) throw HttpError("TLS: cannot set SNI");
      if (opt.verify) ws.next_layer().set_verify_callback(ssl::host_name_verification(u.host));
      m.run(ws, opt.connect_timeout_s + 1, "TLS handshake", [&](auto& s, auto done) {
        s.next_layer().async_handshake(ssl::stream_base::client, [done](beast::error_code e) { done(e); });
      });
    }
    tcp_layer.expires_never();
    websocket::stream_base::timeout t = websocket::stream_base::timeout::suggested(beast::role_type::client);
    t.handshake_timeout = ms(opt.connect_timeout_s);
    ws.set_option(t);
    ws.set_option(websocket::stream_base::decorator([&](websocket::request_type& req) {
      req.set(http::field::user_agent, opt.user_agent);
      for (const auto& [k, v] : headers) req.set(k, v);
    }));
    websocket::response_type resp;
    try {
      m.run(ws, opt.connect_timeout_s + 1, "websocket handshake", [&](auto& s, auto done) {
        s.async_handshake(resp, u.host, u.prefix + target, [done](beast::error_code e) { done(e); });
      });
    } catch (const beast::system_error& e) {
      if (resp.result_int() != 0 && resp.result_int() != 101)
        throw HttpError(std::string(kRefused) + std::to_string(resp.result_int()) + " " + resp.body());
      throw HttpError(std::string("websocket handshake: ") + e.what());
    }
    m.open = true;
  };
  try {
    if (u.tls) {
      m.ctx.set_verify_mode(opt.verify ? ssl::verify_peer : ssl::verify_none);
      if (opt.verify) {
        beast::error_code ec;
        if (opt.ca_file.empty())
          m.ctx.set_default_verify_paths(ec);
        else
          m.ctx.load_verify_file(opt.ca_file, ec);
        if (ec) throw HttpError("cannot load CA file '" + opt.ca_file + "': " + ec.message());
      }
      setup(m.ws.emplace<Impl::Tls>(m.ioc, m.ctx));
    } else {
      setup(m.ws.emplace<Impl::Plain>(m.ioc));
    }
  } catch (const beast::system_error& e) {
    throw HttpError(std::string("websocket: ") + e.what());
  }
}

WsClient::~WsClient() = default;

void WsClient::send(const std::string& text) {
  std::visit([&](auto& ws) {
    if constexpr (!std::is_same_v<std::decay_t<decltype(ws)>, std::monostate>) {
      try {
        impl_->run(ws, 10, "websocket write", [&](auto& s, auto done) {
          s.text(true);
          s.async_write(asio::buffer(text), [done](beast::error_code e, std::size_t) { done(e); });
        });
      } catch (const beast::system_error& e) {
        throw HttpError(std::string("websocket write: ") + e.what());
      }
    }
  }, impl_->ws);
}

std::optional<std::string> WsClient::read(double timeout_s) {
  Impl& m = *impl_;
  if (!m.open) return std::nullopt;
  std::optional<std::string> out;
  std::visit([&](auto& ws) {
    if constexpr (!std::is_same_v<std::decay_t<decltype(ws)>, std::monostate>) {
      // One read stays pending across calls: a timeout returns nullopt and the next call goes
      // on waiting for the same message (cancelling a websocket read would break the stream).
      if (!m.reading) {
        m.reading = true;
        m.read_done = false;
        ws.async_read(m.buffer, [&m](beast::error_code e, std::size_t) {
          m.read_ec = e;
          m.read_done = true;
        });
      }
      const auto until = std::chrono::steady_clock::now() + ms(timeout_s);
      m.ioc.restart();
      while (!m.read_done && std::chrono::steady_clock::now() < until) m.ioc.run_one_until(until);
      if (!m.read_done) return;
      m.reading = false;
      if (m.read_ec) {
        m.open = false;
        m.code = static_cast<std::uint16_t>(ws.reason().code);
        m.reason = std::string(ws.reason().reason.c_str());
        return;
      }
      out = beast::buffers_to_string(m.buffer.data());
      m.buffer.consume(m.buffer.size());
    }
  }, m.ws);
  return out;
}

bool WsClient::is_open() const { return impl_->open; }
std::uint16_t WsClient::close_code() const { return impl_->code; }
std::string WsClient::close_reason() const { return impl_->reason; }

void WsClient::close() {
  if (!impl_->open) return;
  impl_->open = false;
  std::visit([&](auto& ws) {
    if constexpr (!std::is_same_v<std::decay_t<decltype(ws)>, std::monostate>) {
      try {
        impl_->run(ws, 2, "websocket close", [&](auto& s, auto done) { s.async_close(websocket::close_code::normal, [done](beast::error_code e) { done(e); }); });
      } catch (const std::exception&) {
      }
    }
  }, impl_->ws);
}

int WsClient::refused_status(const HttpError& e) {
  const std::string w = e.what();
  const auto p = w.find(kRefused);
  if (p == std::string::npos) return 0;
  return std::atoi(w.c_str() + p + std::string(kRefused).size());
}

}  // namespace paxsense::net
