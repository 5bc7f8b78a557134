#pragma once
// Internal to the HTTP front end (included only by http_server.cpp): one accepted websocket.
// Owns the stream taken over from the HTTP session, reads messages, writes a queue of text
// messages one at a time, pings when idle (Beast's keep-alive pings) and closes a peer that
// stops answering. Every callback into the application runs on the connection's strand.

#include <boost/asio/dispatch.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <chrono>
#include <deque>
#include <memory>
#include <string>

#include "server/http/detail/server_state.hpp"

namespace paxsense::server::detail {

template <class Stream>
class WebSocketSession : public SessionBase,
                         public WebSocketPeer,
                         public std::enable_shared_from_this<WebSocketSession<Stream>> {
 public:
  WebSocketSession(std::shared_ptr<HttpServer::Impl> srv, Stream&& stream, std::string remote)
      : srv_(std::move(srv)), ws_(std::move(stream)), strand_(ws_.get_executor()), remote_(std::move(remote)) {}
  ~WebSocketSession() override { srv_->remove(this); }

  void start(boost::beast::http::request<boost::beast::http::string_body> req,
             std::function<WebSocketHandlers(std::shared_ptr<WebSocketPeer>)> accept) {
    namespace websocket = boost::beast::websocket;
    srv_->add(this);
    boost::beast::get_lowest_layer(ws_).expires_never();  // the websocket has its own timeouts
    websocket::stream_base::timeout t{};
    t.handshake_timeout = ms(10);
    t.idle_timeout = ms(srv_->opt.ws_idle_timeout_s);
    t.keep_alive_pings = true;
    ws_.set_option(t);
    ws_.set_option(websocket::stream_base::decorator(
        [name = srv_->opt.server_name](websocket::response_type& res) { res.set(boost::beast::http::field::server, name); }));
    ws_.read_message_max(srv_->opt.ws_message_limit);
    accept_ = std::move(accept);
    req_ = std::move(req);
    ws_.async_accept(req_, [self = this->shared_from_this()](boost::beast::error_code ec) {
      if (ec) return self->finish();
      self->open_ = true;
      if (self->srv_->stopping) self->close_code_ = 1001, self->close_reason_ = "server shutting down";
      if (self->close_code_) {  // close() was called during the handshake
        self->read();
        return self->do_close(*self->close_code_, self->close_reason_);
      }
      self->handlers_ = self->accept_(self);
      self->accept_ = nullptr;
      self->read();
      if (!self->queue_.empty()) self->write_next();
    });
  }

  void send(std::shared_ptr<const std::string> text) override {
    boost::asio::post(strand_, [self = this->shared_from_this(), text = std::move(text)] {
      if (self->finished_ || self->closing_) return;
      self->queue_.push_back(text);
      if (self->open_ && !self->writing_) self->write_next();
    });
  }

  void close(std::uint16_t code, const std::string& reason) override {
    boost::asio::post(strand_, [self = this->shared_from_this(), code, reason] { self->do_close(code, reason); });
  }

  const std::string& remote_address() const override { return remote_; }

  // At the server's stop: the close frame (1001, going away), and the connection cut if the peer
  // has not answered it within kStopCloseWait — a client that reads nothing would otherwise hold
  // the stop until its grace ran out (5.0 s for one such client, measured).
  void close_if_idle() override {
    auto self = this->weak_from_this().lock();
    if (!self) return;  // being destroyed (SessionBase)
    boost::asio::post(strand_, [self = std::move(self)] {
      if (self->finished_) return;  // ended already: no close to send, nothing to wait for
      self->do_close(1001, "server shutting down");
      self->stop_timer_.expires_after(kStopCloseWait);
      self->stop_timer_.async_wait([self](boost::beast::error_code ec) {
        if (!ec && !self->finished_) boost::beast::get_lowest_layer(self->ws_).close();
      });
    });
  }

 private:
  void read() {
    ws_.async_read(buffer_, [self = this->shared_from_this()](boost::beast::error_code ec, std::size_t) {
      if (ec) return self->finish();
      if (self->ws_.got_text() && self->handlers_.on_message) self->handlers_.on_message(boost::beast::buffers_to_string(self->buffer_.data()));
      self->buffer_.consume(self->buffer_.size());
      self->read();
    });
  }

  void write_next() {
    writing_ = true;
    ws_.text(true);
    ws_.async_write(boost::asio::buffer(*queue_.front()), [self = this->shared_from_this()](boost::beast::error_code ec, std::size_t) {
      self->writing_ = false;
      if (ec) return self->finish();
      self->queue_.pop_front();
      if (self->handlers_.on_sent) self->handlers_.on_sent(self->queue_.size());
      if (self->close_code_) return self->do_close(*self->close_code_, self->close_reason_);
      if (!self->queue_.empty()) self->write_next();
    });
  }

  void do_close(std::uint16_t code, const std::string& reason) {
    if (finished_ || closing_) return;
    if (!open_) {  // handshake still running: close after it
      close_code_ = code;
      close_reason_ = reason;
      return;
    }
    if (writing_) {  // a frame is being written: close after it
      close_code_ = code;
      close_reason_ = reason;
      return;
    }
    closing_ = true;
    queue_.clear();
    boost::beast::websocket::close_reason cr;
    cr.code = code;
    cr.reason = reason.substr(0, 120);  // a close frame's reason is at most 123 bytes
    ws_.async_close(cr, [self = this->shared_from_this()](boost::beast::error_code) {
      // The read loop ends with `closed` once the peer answered (or the timeout passed).
    });
  }

  void finish() {
    if (finished_) return;
    finished_ = true;
    stop_timer_.cancel();
    queue_.clear();
    auto h = std::move(handlers_);
    handlers_ = {};
    if (h.on_closed) h.on_closed();
  }

  static constexpr std::chrono::milliseconds kStopCloseWait{500};

  std::shared_ptr<HttpServer::Impl> srv_;
  boost::beast::websocket::stream<Stream> ws_;
  // The connection's strand, for send(), close() and close_if_idle() from other threads (which
  // must not touch ws_ itself).
  const boost::asio::any_io_executor strand_;
  boost::asio::steady_timer stop_timer_{ws_.get_executor()};
  std::string remote_;
  boost::beast::http::request<boost::beast::http::string_body> req_;
  std::function<WebSocketHandlers(std::shared_ptr<WebSocketPeer>)> accept_;
  WebSocketHandlers handlers_;
  boost::beast::flat_buffer buffer_;
  std::deque<std::shared_ptr<const std::string>> queue_;
  bool open_ = false, writing_ = false, closing_ = false, finished_ = false;
  std::optional<std::uint16_t> close_code_;
  std::string close_reason_;
};

}  // namespace paxsense::server::detail
