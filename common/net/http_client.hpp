#pragma once
// Blocking HTTP/1.1 client over TLS (https://) or plain TCP (http://), with keep-alive.
//
// One connection, opened on first use and reused; a request after the server closed it
// reconnects once. Connect and per-request timeouts are enforced (a stalled server surfaces as
// HttpError, never a hang). TLS verifies the server certificate against ca_file (or the system
// store when empty) and its host name or IP, unless verify is false (a CA file changed since it
// was loaded is loaded again for the next connection: a bundle that gains a server's renewed
// certificate takes effect without a new client); pin_sha256, when not
// empty, also requires the server's public key (SPKI) to hash to one of its values (the key in
// use and the next one, so that a server can change its key without cutting its clients off).
//
// Errors: transport failures (resolve, connect, TLS, timeouts, a connection cut mid-response)
// throw HttpError; any HTTP status is a normal return. Not thread-safe: one client per thread.
// Boost.Beast stays inside http_client.cpp.

#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace paxsense::net {

class HttpError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct HttpClientOptions {
  std::string base_url;              // "https://127.0.0.1:8443"
  std::string ca_file;               // PEM bundle; empty: system default store
  bool verify = true;                // verify the certificate chain and name
  std::vector<std::string> pin_sha256;  // SPKI SHA-256s (lowercase hex) the server key may have; empty: no pin
  double connect_timeout_s = 10.0;
  double request_timeout_s = 30.0;   // whole request and response
  std::string user_agent = "paxsense";
};

struct HttpResponse {
  int status = 0;
  std::string body;
  std::map<std::string, std::string> headers;  // lowercase names
  std::string header(const std::string& lower_name) const {
    auto it = headers.find(lower_name);
    return it == headers.end() ? std::string() : it->second;
  }
};

class HttpClient {
 public:
  // Throws HttpError for a malformed base_url or unusable CA file.
  explicit HttpClient(const HttpClientOptions& opt);
  ~HttpClient();
  HttpClient(const HttpClient&) = delete;
  HttpClient& operator=(const HttpClient&) = delete;

  HttpResponse request(const std::string& method, const std::string& target, const std::string& body = {},
                       const std::string& content_type = {}, const std::map<std::string, std::string>& headers = {});
  HttpResponse get(const std::string& target, const std::map<std::string, std::string>& headers = {}) {
    return request("GET", target, {}, {}, headers);
  }
  // Drops the connection (the next request reconnects).
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Splits "https://host:port/prefix" into its parts. Throws HttpError when malformed.
struct ParsedUrl {
  bool tls = true;
  std::string host;
  std::string port;
  std::string prefix;  // path prefix without trailing '/'
};
ParsedUrl parse_url(const std::string& url);

}  // namespace paxsense::net
