#include "common/net/http_client.hpp"

#include <openssl/x509.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <cctype>
#include <chrono>
#include <filesystem>
#include <optional>

#include "common/net/crypto.hpp"

namespace paxsense::net {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace ssl = asio::ssl;
using tcp = asio::ip::tcp;

ParsedUrl parse_url(const std::string& url) {
  ParsedUrl u;
  std::string rest;
  if (url.rfind("https://", 0) == 0) {
    u.tls = true;
    rest = url.substr(8);
  } else if (url.rfind("http://", 0) == 0) {
    u.tls = false;
    rest = url.substr(7);
  } else {
    throw HttpError("URL must start with https:// or http://: '" + url + "'");
  }
  const auto slash = rest.find('/');
  std::string hostport = rest.substr(0, slash);
  u.prefix = slash == std::string::npos ? "" : rest.substr(slash);
  while (!u.prefix.empty() && u.prefix.back() == '/') u.prefix.pop_back();
  if (!hostport.empty() && hostport[0] == '[') {
    const auto close = hostport.find(']');
    if (close == std::string::npos) throw HttpError("bad IPv6 literal in URL '" + url + "'");
    u.host = hostport.substr(1, close - 1);
    if (close + 1 < hostport.size() && hostport[close + 1] == ':') u.port = hostport.substr(close + 2);
  } else {
    const auto colon = hostport.rfind(':');
    u.host = hostport.substr(0, colon);
    if (colon != std::string::npos) u.port = hostport.substr(colon + 1);
  }
  if (u.host.empty()) throw HttpError("URL has no host: '" + url + "'");
  if (u.port.empty()) u.port = u.tls ? "443" : "80";
  for (char c : u.port)
    if (!std::isdigit(static_cast<unsigned char>(c))) throw HttpError("bad port in URL '" + url + "'");
  return u;
}

struct HttpClient::Impl {
  HttpClientOptions opt;
  ParsedUrl url;
  asio::io_context ioc;
  std::unique_ptr<ssl::context> ctx;
  // The CA file as ctx loaded it (its modification time and size): a connection made after the
  // file changed loads it again (make_context).
  std::filesystem::file_time_type ca_mtime{};
  std::uintmax_t ca_size = 0;
  std::optional<beast::tcp_stream> plain;
  std::optional<beast::ssl_stream<beast::tcp_stream>> secure;
  beast::flat_buffer buffer;
  bool connected = false;

  beast::tcp_stream& lowest() { return url.tls ? beast::get_lowest_layer(*secure) : *plain; }

  // Runs the io_context until the pending operation completes; the stream's expiry enforces
  // the timeout by closing the socket (the operation then fails with beast::error::timeout).
  void run() {
    ioc.restart();
    ioc.run();
  }

  // A client TLS context: TLS 1.2 and later, verifying against the CA file (or the system
  // store) unless verify is off. HttpError when the CA file cannot be loaded.
  std::unique_ptr<ssl::context> make_context() {
    auto c = std::make_unique<ssl::context>(ssl::context::tls_client);
    c->set_options(ssl::context::default_workarounds | ssl::context::no_sslv2 | ssl::context::no_sslv3 | ssl::context::no_tlsv1 |
                   ssl::context::no_tlsv1_1);
    if (!opt.verify) {
      c->set_verify_mode(ssl::verify_none);
      return c;
    }
    c->set_verify_mode(ssl::verify_peer);
    beast::error_code ec;
    if (opt.ca_file.empty()) {
      c->set_default_verify_paths(ec);
    } else {
      std::error_code fec;
      ca_mtime = std::filesystem::last_write_time(opt.ca_file, fec);
      ca_size = fec ? 0 : std::filesystem::file_size(opt.ca_file, fec);
      c->load_verify_file(opt.ca_file, ec);
    }
    if (ec) throw HttpError("cannot load CA file '" + opt.ca_file + "': " + ec.message());
    return c;
  }
  bool ca_file_changed() const {
    if (!opt.verify || opt.ca_file.empty()) return false;
    std::error_code ec;
    const auto mtime = std::filesystem::last_write_time(opt.ca_file, ec);
    if (ec) return false;
    const auto size = std::filesystem::file_size(opt.ca_file, ec);
    return !ec && (mtime != ca_mtime || size != ca_size);
  }

  void connect() {
    close();
    buffer.clear();
    beast::error_code ec;
    tcp::resolver resolver(ioc);
    tcp::resolver::results_type results;
    resolver.async_resolve(url.host, url.port, [&](beast::error_code e, tcp::resolver::results_type r) {
      ec = e;
      results = std::move(r);
    });
    run();
    if (ec) throw HttpError("cannot resolve " + url.host + ": " + ec.message());
    const auto connect_timeout = std::chrono::milliseconds(static_cast<long>(opt.connect_timeout_s * 1000));
    if (url.tls) {
      if (ca_file_changed()) {
        // A CA bundle updated in place (a server's new certificate added beside the old one)
        // takes effect at the next connection; one that cannot be read leaves the last.
        try {
          ctx = make_context();
        } catch (const HttpError&) {
        }
      }
      secure.emplace(ioc, *ctx);
      if (!SSL_set_tlsext_host_name(secure->native_handle(), url.host.c_str()))
        throw HttpError("cannot set TLS server name");
      if (opt.verify) secure->set_verify_callback(ssl::host_name_verification(url.host));
    } else {
      plain.emplace(ioc);
    }
    lowest().expires_after(connect_timeout);
    lowest().async_connect(results, [&](beast::error_code e, const tcp::endpoint&) { ec = e; });
    run();
    if (ec) throw HttpError("cannot connect to " + url.host + ":" + url.port + ": " + ec.message());
    if (url.tls) {
      lowest().expires_after(connect_timeout);
      secure->async_handshake(ssl::stream_base::client, [&](beast::error_code e) { ec = e; });
      run();
      if (ec) throw HttpError("TLS handshake with " + url.host + " failed: " + ec.message());
      if (!opt.pin_sha256.empty()) check_pin();
    }
    connected = true;
  }

  void check_pin() {
    X509* cert = SSL_get1_peer_certificate(secure->native_handle());
    if (!cert) throw HttpError("server sent no certificate");
    unsigned char* der = nullptr;
    const int n = i2d_PUBKEY(X509_get0_pubkey(cert), &der);
    X509_free(cert);
    if (n <= 0) throw HttpError("cannot read server public key");
    const std::string h = crypto::sha256_hex(std::string_view(reinterpret_cast<char*>(der), static_cast<std::size_t>(n)));
    OPENSSL_free(der);
    bool pinned = false;
    for (const auto& pin : opt.pin_sha256) pinned |= crypto::constant_time_equal(h, pin);
    if (!pinned) throw HttpError("server public key (sha256 " + h + ") matches no pinned SHA-256");
  }

  void close() {
    connected = false;
    beast::error_code ec;
    if (secure) {
      beast::get_lowest_layer(*secure).socket().shutdown(tcp::socket::shutdown_both, ec);
      beast::get_lowest_layer(*secure).close();
      secure.reset();
    }
    if (plain) {
      plain->socket().shutdown(tcp::socket::shutdown_both, ec);
      plain->close();
      plain.reset();
    }
  }

  template <typename Stream>
  HttpResponse exchange(Stream& s, http::request<http::string_body>& req) {
    beast::error_code ec;
    lowest().expires_after(std::chrono::milliseconds(static_cast<long>(opt.request_timeout_s * 1000)));
    http::async_write(s, req, [&](beast::error_code e, std::size_t) { ec = e; });
    run();
    if (ec) throw beast::system_error(ec);
    http::response_parser<http::string_body> parser;
    parser.body_limit(64 * 1024 * 1024);
    http::async_read(s, buffer, parser, [&](beast::error_code e, std::size_t) { ec = e; });
    run();
    if (ec) throw beast::system_error(ec);
    auto& res = parser.get();
    HttpResponse out;
    out.status = static_cast<int>(res.result_int());
    out.body = std::move(res.body());
    for (const auto& f : res) {
      std::string name(f.name_string());
      for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      out.headers[name] = std::string(f.value());
    }
    if (!res.keep_alive()) close();
    return out;
  }
};

HttpClient::HttpClient(const HttpClientOptions& opt) : impl_(std::make_unique<Impl>()) {
  impl_->opt = opt;
  impl_->url = parse_url(opt.base_url);
  impl_->ctx = impl_->make_context();
}

HttpClient::~HttpClient() { impl_->close(); }

void HttpClient::close() { impl_->close(); }

HttpResponse HttpClient::request(const std::string& method, const std::string& target, const std::string& body,
                                 const std::string& content_type, const std::map<std::string, std::string>& headers) {
  Impl& m = *impl_;
  http::request<http::string_body> req;
  req.method_string(method);
  req.target(m.url.prefix + target);
  req.version(11);
  req.set(http::field::host, m.url.host + ":" + m.url.port);
  req.set(http::field::user_agent, m.opt.user_agent);
  req.keep_alive(true);
  for (const auto& [k, v] : headers) req.set(k, v);
  if (!content_type.empty()) req.set(http::field::content_type, content_type);
  if (!body.empty() || method == "POST" || method == "PUT") req.body() = body;
  req.prepare_payload();

  // A reused connection may have been closed by the server while idle: retry once on a fresh one.
  for (int attempt = 0;; ++attempt) {
    const bool reused = m.connected;
    if (!m.connected) m.connect();
    try {
      return m.url.tls ? m.exchange(*m.secure, req) : m.exchange(*m.plain, req);
    } catch (const beast::system_error& e) {
      m.close();
      const bool stale = reused && attempt == 0 && e.code() != beast::error::timeout;
      if (!stale) throw HttpError(method + " " + target + ": " + e.code().message());
    }
  }
}

}  // namespace paxsense::net
