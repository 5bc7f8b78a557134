#include "server/tls_status.hpp"

#include "common/util/time.hpp"

namespace paxsense::server {

std::int64_t days_left(std::int64_t not_after_s, std::int64_t now_s) {
  const std::int64_t d = not_after_s - now_s;
  return d >= 0 ? d / 86400 : -((-d + 86399) / 86400);
}

std::string describe_certificate(const tls::CertificateInfo& c, std::int64_t now_s) {
  return "subject " + (c.subject.empty() ? std::string("(none)") : c.subject) + ", valid until " + format_iso8601_ms(c.not_after_s * 1000) + " (" +
         std::to_string(days_left(c.not_after_s, now_s)) + " days), public key sha256 " + c.public_key_sha256;
}

std::string expiry_warning(const tls::CertificateInfo& c, std::int64_t now_s, int warn_days) {
  const std::string until = format_iso8601_ms(c.not_after_s * 1000);
  if (c.not_after_s <= now_s)
    return "warning: the TLS certificate (" + c.subject + ") expired at " + until + "; agents and browsers refuse it. Install a renewed one and send SIGHUP";
  const std::int64_t d = days_left(c.not_after_s, now_s);
  if (d >= warn_days) return {};
  return "warning: the TLS certificate (" + c.subject + ") expires in " + std::to_string(d) + " day" + (d == 1 ? "" : "s") + ", at " + until +
         "; install a renewed one and send SIGHUP";
}

}  // namespace paxsense::server
