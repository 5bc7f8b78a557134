// The fleet's rows in the store: API keys (kept as their SHA-256; a key itself is returned only when made).
#include <cstdint>

#include "common/net/crypto.hpp"
#include "common/util/time.hpp"
#include "server/store/read_lease.hpp"
#include "server/store/store.hpp"

namespace paxsense::server {

std::string Store::create_api_key(Role role, const std::string& label) {
  std::string id;
  return create_api_key_with_id(role, label, &id);
}

std::optional<ApiKeyRow> Store::api_key(const std::string& key) {
  auto lease = read();
  db::Statement s(*lease, "SELECT key_id, role, label, key_sha256, expires_ms, last_used_ms FROM api_keys WHERE key_sha256 = ? AND revoked_ms IS NULL");
  const std::string h = crypto::sha256_hex(key);
  s.bind(1, h);
  if (!s.step() || !crypto::constant_time_equal(s.text(3), h)) return std::nullopt;
  ApiKeyRow k;
  k.key_id = s.text(0);
  k.role = role_from_name(s.text(1));
  k.label = s.text(2);
  if (!s.is_null(4)) k.expires_ms = s.int64(4);
  if (!s.is_null(5)) k.last_used_ms = s.int64(5);
  return k;
}

void Store::touch_api_key(const std::string& key_id, std::int64_t now_ms) {
  std::lock_guard l(write_mu_);
  db::Statement s(*writer_, "UPDATE api_keys SET last_used_ms = ? WHERE key_id = ?");
  s.bind(1, now_ms).bind(2, key_id).run();
}

int Store::api_key_count(Role role) {
  auto lease = read();
  db::Statement s(*lease, "SELECT COUNT(*) FROM api_keys WHERE role = ? AND revoked_ms IS NULL");
  s.bind(1, role_name(role));
  s.step();
  return static_cast<int>(s.int64(0));
}

std::string Store::create_api_key_with_id(Role role, const std::string& label, std::string* key_id, std::optional<std::int64_t> expires_ms) {
  const std::string key = "pxk_" + crypto::random_token(32);
  *key_id = "key-" + crypto::random_token(9);
  std::lock_guard l(write_mu_);
  db::Statement s(*writer_, "INSERT INTO api_keys(key_id, key_sha256, role, label, created_ms, expires_ms) VALUES (?,?,?,?,?,?)");
  s.bind(1, *key_id).bind(2, crypto::sha256_hex(key)).bind(3, role_name(role)).bind(4, label).bind(5, utc_now_ms());
  if (expires_ms)
    s.bind(6, *expires_ms);
  else
    s.bind_null(6);
  s.run();
  return key;
}

void Store::revoke_api_key(const std::string& key_id) {
  std::lock_guard l(write_mu_);
  db::Statement s(*writer_, "UPDATE api_keys SET revoked_ms = COALESCE(revoked_ms, ?) WHERE key_id = ?");
  s.bind(1, utc_now_ms()).bind(2, key_id).run();
  if (writer_->changes() != 1) throw NotFound("no API key '" + key_id + "'");
}

std::vector<ApiKeyRow> Store::api_keys() {
  auto lease = read();
  db::Statement s(*lease, "SELECT key_id, role, label, created_ms, expires_ms, revoked_ms, last_used_ms FROM api_keys ORDER BY created_ms, key_id");
  std::vector<ApiKeyRow> out;
  while (s.step()) {
    ApiKeyRow k;
    k.key_id = s.text(0);
    k.role = role_from_name(s.text(1));
    k.label = s.text(2);
    k.created_ms = s.int64(3);
    if (!s.is_null(4)) k.expires_ms = s.int64(4);
    if (!s.is_null(5)) k.revoked_ms = s.int64(5);
    if (!s.is_null(6)) k.last_used_ms = s.int64(6);
    out.push_back(std::move(k));
  }
  return out;
}

}  // namespace paxsense::server
