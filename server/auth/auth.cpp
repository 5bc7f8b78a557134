#include "server/auth/auth.hpp"

#include "common/util/time.hpp"

namespace paxsense::server {

Principal authenticate(Store& store, const Request& req) {
  Principal p;
  const std::string h = req.header("authorization");
  if (h.size() < 8 || (h.compare(0, 7, "Bearer ") != 0 && h.compare(0, 7, "bearer ") != 0)) return p;
  std::string secret = h.substr(7);
  while (!secret.empty() && secret.front() == ' ') secret.erase(0, 1);
  if (secret.empty() || secret.size() > 256) return p;
  p.presented = true;
  if (secret.rfind("pxk_", 0) == 0) {
    if (auto k = store.api_key(secret)) {
      if (k->expires_ms && *k->expires_ms <= utc_now_ms()) return p.expired = true, p;
      p.kind = k->role == Role::kAdmin ? Principal::Kind::kAdmin : Principal::Kind::kViewer;
      p.id = k->key_id;
      req.principal = p.id;
      // When the key was last used, written at most once per kKeyLastUsedStepMs (a dashboard's
      // key is used every few seconds); best effort: a database that cannot take the write
      // (full, busy) never refuses the request.
      if (const std::int64_t now = utc_now_ms(); !k->last_used_ms || now - *k->last_used_ms >= kKeyLastUsedStepMs) {
        try {
          store.touch_api_key(k->key_id, now);
        } catch (const std::exception&) {
        }
      }
    }
    return p;
  }
  if (auto d = store.device_by_token(secret)) {
    if (d->expires_ms && *d->expires_ms <= utc_now_ms()) return p.expired = true, p;
    p.kind = Principal::Kind::kDevice;
    p.id = d->device_id;
    req.principal = p.id;
    p.car_id = d->car_id;
  }
  return p;
}

Response unauthorized(bool expired) {
  Response r = expired ? error_response(401, "credential_expired", "this key or token has expired; ask an admin for a new one")
                       : error_response(401, "unauthorized", "missing, unknown or revoked credential");
  r.headers["WWW-Authenticate"] = expired ? "Bearer error=\"invalid_token\", error_description=\"expired\"" : "Bearer";
  return r;
}

Response unauthorized(const Principal& p) { return unauthorized(p.expired); }

Response forbidden(const std::string& why) { return error_response(403, "forbidden", why); }

}  // namespace paxsense::server
