#include "server/tls_status.hpp"

#include <catch2/catch.hpp>

using namespace paxsense;
using namespace paxsense::server;

TEST_CASE("days left of a certificate, rounded down, negative once past", "[tls]") {
  const std::int64_t now = 1'800'000'000;
  CHECK(days_left(now + 30 * 86400, now) == 30);
  CHECK(days_left(now + 30 * 86400 - 1, now) == 29);
  CHECK(days_left(now, now) == 0);
  CHECK(days_left(now - 1, now) == -1);
  CHECK(days_left(now - 86400, now) == -1);
  CHECK(days_left(now - 86401, now) == -2);
}

TEST_CASE("the expiry warning comes within its days and after the end", "[tls]") {
  const std::int64_t now = 1'800'000'000;
  tls::CertificateInfo c{"CN = fleet.example", now + 40 * 86400, std::string(64, 'c')};
  CHECK(expiry_warning(c, now).empty());
  CHECK(describe_certificate(c, now).find("CN = fleet.example, valid until 2027-") != std::string::npos);
  CHECK(describe_certificate(c, now).find("(40 days), public key sha256 cccc") != std::string::npos);
  c.not_after_s = now + 30 * 86400;
  CHECK(expiry_warning(c, now).empty());
  c.not_after_s = now + 30 * 86400 - 1;
  CHECK(expiry_warning(c, now).find("expires in 29 days") != std::string::npos);
  c.not_after_s = now + 86400 + 5;
  CHECK(expiry_warning(c, now).find("expires in 1 day,") != std::string::npos);
  CHECK(expiry_warning(c, now, 0).empty());
  c.not_after_s = now;
  CHECK(expiry_warning(c, now).find("expired at") != std::string::npos);
}
