#pragma once
// Who is calling: resolves "Authorization: Bearer X" to an admin or viewer API key or to a
// device token. Secrets are compared by their SHA-256 (stored hashed); nothing is logged.

#include <cstdint>
#include <string>

#include "server/http/message.hpp"
#include "server/store/store.hpp"

namespace paxsense::server {

struct Principal {
  enum class Kind { kNone, kViewer, kAdmin, kDevice };
  Kind kind = Kind::kNone;
  std::string id;      // key id or device id
  std::string car_id;  // for devices
  bool presented = false;  // a bearer value was sent (even if unknown)
  bool expired = false;    // it was a known key or token past its expiry (kind is kNone)
};

// An API key's last use is recorded to within this (GET /api/v1/keys: "last_used").
inline constexpr std::int64_t kKeyLastUsedStepMs = 10 * 60000;

// Also notes the principal's id in req.principal (for the access log), and an API key's use
// (Store::touch_api_key, once per kKeyLastUsedStepMs).
Principal authenticate(Store& store, const Request& req);

// Standard refusals: 401 when no/unknown credential (code "credential_expired" for an expired
// one), 403 when the credential lacks the right.
Response unauthorized(bool expired = false);
Response unauthorized(const Principal& p);
Response forbidden(const std::string& why);

}  // namespace paxsense::server
