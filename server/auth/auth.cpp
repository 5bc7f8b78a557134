#include "server/auth/auth.hpp"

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
      p.kind = k->role == Role::kAdmin ? Principal::Kind::kAdmin : Principal::Kind::kViewer;
      p.id = k->key_id;
    }
    return p;
  }
  if (auto d = store.device_by_token(secret)) {
    p.kind = Principal::Kind::kDevice;
    p.id = d->device_id;
    p.car_id = d->car_id;
  }
  return p;
}

Response unauthorized() {
  Response r = error_response(401, "unauthorized", "missing, unknown or revoked credential");
  r.headers["WWW-Authenticate"] = "Bearer";
  return r;
}

Response forbidden(const std::string& why) { return error_response(403, "forbidden", why); }

}  // namespace paxsense::server
