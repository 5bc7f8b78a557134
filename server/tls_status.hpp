#pragma once
// The served TLS certificate as an operator watches it: until when it is valid, how its reloads
// went (GET /metrics), and the log lines that say so. The certificate itself is the HTTP front
// end's (HttpServer::reload_tls); this only describes it.

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>

#include "common/net/tls.hpp"

namespace paxsense::server {

// Thread-safe.
class TlsStatus {
 public:
  // The certificate now served (at start, and after each reload that installed one).
  void set_served(const tls::CertificateInfo& c) {
    std::lock_guard l(mu_);
    served_ = c;
  }
  // The certificate served; not_after_s 0 while there is none (plain HTTP).
  tls::CertificateInfo served() const {
    std::lock_guard l(mu_);
    return served_;
  }
  std::atomic<std::int64_t> reloads{0};  // reloads that installed a certificate (SIGHUP)
  std::atomic<std::int64_t> reload_failures{0};

 private:
  mutable std::mutex mu_;
  tls::CertificateInfo served_;
};

// Days left before not_after_s at now_s, rounded down (negative once expired).
std::int64_t days_left(std::int64_t not_after_s, std::int64_t now_s);

// One line about a certificate for the log: "subject CN = …, O = …, valid until
// 2029-03-22T10:00:00.000Z (825 days), public key sha256 …" (the pin an agent's
// "server_key_sha256" takes).
std::string describe_certificate(const tls::CertificateInfo& c, std::int64_t now_s);

// The warning to log when the certificate is within warn_days of its end or past it; empty
// otherwise.
std::string expiry_warning(const tls::CertificateInfo& c, std::int64_t now_s, int warn_days = 30);

}  // namespace paxsense::server
