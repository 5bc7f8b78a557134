#pragma once
// Internal to the HTTP front end (included only by http_server.cpp): one accepted HTTP
// connection, plain or TLS (Stream). Runs the TLS handshake, reads each request's header, checks
// its route's body limit (413 for a larger body, read and discarded up to 4 MiB first so that
// the client sees the answer), answers 100-continue, reads the body, calls the server's handler
// and writes its response, keeping the connection alive when the client asks; each phase has its
// own timeout (HttpServer's options). A websocket upgrade the server accepts hands the stream to
// a WebSocketSession. Every handler runs on the connection's strand; close_if_idle is the one
// call from another thread.

#include <boost/asio/dispatch.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <cctype>
#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>

#include "server/http/detail/server_state.hpp"
#include "server/http/detail/websocket_session.hpp"

namespace paxsense::server::detail {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace ssl = asio::ssl;
using tcp = asio::ip::tcp;

template <class Stream>
class Session : public SessionBase, public std::enable_shared_from_this<Session<Stream>> {
 public:
  template <class... Args>
  Session(std::shared_ptr<HttpServer::Impl> srv, tcp::socket&& sock, Args&&... args)
      : srv_(std::move(srv)), stream_(std::move(sock), std::forward<Args>(args)...), strand_(stream_.get_executor()) {
    beast::error_code ec;
    auto ep = beast::get_lowest_layer(stream_).socket().remote_endpoint(ec);
    remote_ = ec ? "" : ep.address().to_string();
  }
  ~Session() override { srv_->remove(this); }

  void start() {
    srv_->add(this);
    asio::dispatch(stream_.get_executor(), [self = this->shared_from_this()] { self->handshake(); });
  }

  // Called from the stop's thread: it touches only strand_ (fixed at construction) there, never
  // stream_, which the connection's own handlers use, and an upgrade moves into its websocket
  // session (a moved-from stream has no executor: reading it here crashed the stop).
  void close_if_idle() override {
    auto self = this->weak_from_this().lock();
    if (!self) return;  // being destroyed (SessionBase)
    asio::post(strand_, [self = std::move(self)] {
      if (self->idle_) self->close_now();  // (nothing once the stream is gone: closed_)
    });
  }

 private:
  static constexpr bool kTls = !std::is_same_v<Stream, beast::tcp_stream>;
  static constexpr std::size_t kDrainLimit = 4 * 1024 * 1024;

  void handshake() {
    if constexpr (kTls) {
      beast::get_lowest_layer(stream_).expires_after(ms(srv_->opt.header_timeout_s));
      stream_.async_handshake(ssl::stream_base::server, [self = this->shared_from_this()](beast::error_code ec) {
        if (ec) return self->close();
        self->read_header();
      });
    } else {
      read_header();
    }
  }

  void read_header() {
    if (srv_->stopping) return close();
    idle_ = true;
    parser_.emplace();
    parser_->header_limit(static_cast<std::uint32_t>(srv_->opt.header_limit));
    parser_->body_limit(boost::none);  // checked per route once the header is in
    beast::get_lowest_layer(stream_).expires_after(ms(srv_->opt.idle_timeout_s));
    http::async_read_header(stream_, buffer_, *parser_, [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
      self->on_header(ec);
    });
  }

  void on_header(beast::error_code ec) {
    idle_ = false;
    started_ = std::chrono::steady_clock::now();
    if (ec == http::error::header_limit) return reply_and_close(431, "header_too_large", "request header too large");
    if (ec) {
      if (ec != http::error::end_of_stream && ec != beast::error::timeout && ec != asio::error::operation_aborted &&
          ec != asio::ssl::error::stream_truncated && ec != asio::error::eof && ec != asio::error::connection_reset)
        return reply_and_close(400, "bad_request", "malformed request: " + ec.message());
      return close();
    }
    auto& h = parser_->get();
    std::string path;
    std::map<std::string, std::string> query;
    if (!parse_target(std::string(h.target()), &path, &query)) return reply_and_close(400, "bad_request", "malformed URL");
    std::size_t limit = srv_->body_limit(std::string(h.method_string()), path);
    if (limit == 0) limit = 16 * 1024;
    if (parser_->content_length() && *parser_->content_length() > limit) {
      // Too large. Up to kDrainLimit the body is read and discarded first, so a client that
      // does not wait for 100-continue still reads the 413 instead of a reset connection.
      if (*parser_->content_length() > kDrainLimit)
        return reply_and_close(413, "payload_too_large", "request body exceeds " + std::to_string(limit) + " bytes");
      too_large_ = limit;
      limit = static_cast<std::size_t>(*parser_->content_length());
    }
    parser_->body_limit(limit);
    beast::get_lowest_layer(stream_).expires_after(ms(srv_->opt.body_timeout_s));
    if (beast::iequals(h[http::field::expect], "100-continue") && !parser_->is_done()) {
      auto cont = std::make_shared<http::response<http::empty_body>>(http::status::continue_, 11);
      http::async_write(stream_, *cont, [self = this->shared_from_this(), cont](beast::error_code e, std::size_t) {
        if (e) return self->close();
        self->read_body();
      });
      return;
    }
    read_body();
  }

  void read_body() {
    http::async_read(stream_, buffer_, *parser_, [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec == http::error::body_limit) return self->reply_and_close(413, "payload_too_large", "request body too large");
      if (ec) return self->close();
      if (self->too_large_)
        return self->reply_and_close(413, "payload_too_large", "request body exceeds " + std::to_string(self->too_large_) + " bytes");
      self->handle();
    });
  }

  void handle() {
    auto msg = parser_->release();
    const bool upgrade = srv_->upgrade && beast::websocket::is_upgrade(msg);
    Request req;
    req.method = std::string(msg.method_string());
    req.target = std::string(msg.target());
    parse_target(req.target, &req.path, &req.query);
    for (const auto& f : msg) {
      std::string name(f.name_string());
      for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      req.headers[name] = std::string(f.value());
    }
    req.body = std::move(msg.body());
    req.remote_address = remote_;
    if (upgrade) return handle_upgrade(std::move(req), std::move(msg));
    Response res = srv_->handler(req);
    write(std::move(req), std::move(res), msg.keep_alive() && !srv_->stopping);
  }

  // A websocket upgrade: refused with a response, or the stream moves to a websocket session.
  void handle_upgrade(Request req, http::request<http::string_body> msg) {
    UpgradeDecision d = srv_->upgrade(req);
    if (d.refuse || !d.accept) return write(std::move(req), d.refuse ? *d.refuse : error_response(400, "bad_request", "upgrade refused"), false);
    if (srv_->stopping) return write(std::move(req), error_response(503, "shutting_down", "server is shutting down"), false);
    if (srv_->access_log) {
      Response r;
      r.status = 101;
      srv_->access_log(req, r, std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count());
    }
    closed_ = true;  // the stream is no longer this session's
    std::make_shared<WebSocketSession<Stream>>(srv_, std::move(stream_), remote_)->start(std::move(msg), std::move(d.accept));
  }

  void reply_and_close(int status, const std::string& code, const std::string& message) {
    Request req;
    req.remote_address = remote_;
    req.route = "(rejected)";
    write(std::move(req), error_response(status, code, message), false);
  }

  void write(Request req, Response res, bool keep_alive) {
    auto out = std::make_shared<http::response<http::string_body>>();
    out->version(11);
    out->result(static_cast<unsigned>(res.status));
    out->set(http::field::server, srv_->opt.server_name);
    out->set(http::field::content_type, res.content_type);
    for (const auto& [k, v] : res.headers) out->set(k, v);
    const bool head = req.method == "HEAD";
    out->body() = head ? std::string() : res.body;
    out->prepare_payload();
    if (head) out->content_length(res.body.size());
    out->keep_alive(keep_alive);
    beast::get_lowest_layer(stream_).expires_after(ms(srv_->opt.body_timeout_s));
    auto self = this->shared_from_this();
    http::async_write(stream_, *out, [self, out, keep_alive, req = std::move(req), res = std::move(res)](beast::error_code ec, std::size_t) {
      if (self->srv_->access_log && !req.method.empty()) {
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - self->started_).count();
        self->srv_->access_log(req, res, secs);
      }
      if (ec || !keep_alive) return self->close();
      self->read_header();
    });
  }

  // At the server's stop an idle connection is cut at once, without TLS's close_notify exchange:
  // its client is between requests (HTTP lets a server close an idle persistent connection), and
  // a client that does not read would hold the exchange until the stop's grace ran out (5 s for
  // one silent keep-alive client, measured).
  void close_now() {
    if (closed_) return;
    closed_ = true;
    beast::error_code e;
    beast::get_lowest_layer(stream_).socket().shutdown(tcp::socket::shutdown_both, e);
    beast::get_lowest_layer(stream_).close();
  }

  void close() {
    if (closed_) return;
    closed_ = true;
    beast::error_code ec;
    if constexpr (kTls) {
      beast::get_lowest_layer(stream_).expires_after(std::chrono::seconds(2));
      stream_.async_shutdown([self = this->shared_from_this()](beast::error_code) {
        beast::error_code e;
        beast::get_lowest_layer(self->stream_).socket().shutdown(tcp::socket::shutdown_both, e);
        beast::get_lowest_layer(self->stream_).close();
      });
    } else {
      stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
      stream_.close();
    }
  }

  std::shared_ptr<HttpServer::Impl> srv_;
  Stream stream_;
  const asio::any_io_executor strand_;  // the connection's strand, stream_'s executor at the start
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::string remote_;
  bool idle_ = false;
  bool closed_ = false;
  std::size_t too_large_ = 0;  // the route's limit when the body is read only to be discarded
  std::chrono::steady_clock::time_point started_;
};

}  // namespace paxsense::server::detail
