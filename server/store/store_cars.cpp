// The fleet's rows in the store: cars, their devices and the devices' health.
#include <cstdint>

#include "common/net/crypto.hpp"
#include "common/util/time.hpp"
#include "server/store/read_lease.hpp"
#include "server/store/store.hpp"

namespace paxsense::server {

namespace {

CarRow car_from(db::Statement& s) {
  CarRow c;
  c.car_id = s.text(0);
  c.label = s.text(1);
  c.car_class = s.text(2);
  c.created_ms = s.int64(3);
  if (!s.is_null(4)) c.retired_ms = s.int64(4);
  if (!s.is_null(5)) c.train_id = s.text(5);
  if (!s.is_null(6)) c.position = static_cast<int>(s.int64(6));
  c.calibration = s.opt_text(7);
  return c;
}

const char* kCarSelect =
    "SELECT c.car_id, c.label, c.car_class, c.created_ms, c.retired_ms, t.train_id, t.position, c.calibration "
    "FROM cars c LEFT JOIN train_cars t ON t.car_id = c.car_id";

DeviceRow device_from(db::Statement& s) {
  DeviceRow d;
  d.device_id = s.text(0);
  d.car_id = s.text(1);
  d.created_ms = s.int64(2);
  if (!s.is_null(3)) d.revoked_ms = s.int64(3);
  if (!s.is_null(4)) d.last_seen_ms = s.int64(4);
  d.agent_version = s.opt_text(5);
  if (!s.is_null(6)) d.spool_depth = s.int64(6);
  if (!s.is_null(7)) d.drops = s.int64(7);
  if (!s.is_null(8)) d.expires_ms = s.int64(8);
  if (!s.is_null(9)) d.uptime_s = s.int64(9);
  d.sensor_status = s.opt_text(10);
  if (!s.is_null(11)) d.dropped_samples = s.int64(11);
  if (!s.is_null(12)) d.cpu_temp_c = s.real(12);
  if (!s.is_null(13)) d.clock_offset_ms = s.int64(13);
  if (!s.is_null(14)) d.clock_synced = s.int64(14) != 0;
  if (!s.is_null(15)) d.previous_token_until_ms = s.int64(15);
  return d;
}

const char* kDeviceSelect =
    "SELECT device_id, car_id, created_ms, revoked_ms, last_seen_ms, agent_version, spool_depth, drops, expires_ms, uptime_s, sensor_status,"
    " dropped_samples, cpu_temp_c, clock_offset_ms, clock_synced, previous_token_until_ms FROM devices";

}  // namespace

CarRow Store::create_car(const std::string& car_id, const std::string& label, const std::string& car_class) {
  std::lock_guard l(write_mu_);
  db::Statement s(*writer_, "INSERT INTO cars(car_id, label, car_class, created_ms) VALUES (?,?,?,?)");
  s.bind(1, car_id).bind(2, label).bind(3, car_class).bind(4, utc_now_ms());
  try {
    s.run();
  } catch (const db::SqliteError& e) {
    if (e.is_constraint()) throw Conflict("car '" + car_id + "' already exists");
    throw;
  }
  CarRow c;
  c.car_id = car_id;
  c.label = label;
  c.car_class = car_class;
  return c;
}

std::optional<CarRow> Store::car(const std::string& car_id) {
  auto lease = read();
  db::Statement s(*lease, std::string(kCarSelect) + " WHERE c.car_id = ?");
  s.bind(1, car_id);
  if (!s.step()) return std::nullopt;
  return car_from(s);
}

std::vector<CarRow> Store::cars() {
  auto lease = read();
  db::Statement s(*lease, std::string(kCarSelect) + " ORDER BY c.car_id");
  std::vector<CarRow> out;
  while (s.step()) out.push_back(car_from(s));
  return out;
}

void Store::set_calibration(const std::string& car_id, const std::string& calibration_json) {
  std::lock_guard l(write_mu_);
  db::Statement s(*writer_, "UPDATE cars SET calibration = ? WHERE car_id = ?");
  s.bind(1, calibration_json).bind(2, car_id).run();
  if (writer_->changes() != 1) throw NotFound("no car '" + car_id + "'");
}

bool Store::clear_calibration(const std::string& car_id) {
  std::lock_guard l(write_mu_);
  db::Statement c(*writer_, "SELECT calibration IS NOT NULL FROM cars WHERE car_id = ?");
  c.bind(1, car_id);
  if (!c.step()) throw NotFound("no car '" + car_id + "'");
  if (c.int64(0) == 0) return false;
  db::Statement s(*writer_, "UPDATE cars SET calibration = NULL WHERE car_id = ?");
  s.bind(1, car_id).run();
  return true;
}

std::pair<DeviceRow, std::string> Store::create_device(const std::string& car_id, std::optional<std::int64_t> expires_ms) {
  const std::string token = crypto::random_token(32);
  DeviceRow d;
  d.car_id = car_id;
  d.device_id = "dev-" + car_id.substr(0, 20) + "-" + crypto::random_token(6).substr(0, 6);
  for (char& c : d.device_id)
    if (c == '_') c = '-';
  d.created_ms = utc_now_ms();
  d.expires_ms = expires_ms;
  std::lock_guard l(write_mu_);
  db::Transaction tx(*writer_);
  {
    db::Statement c(*writer_, "SELECT 1 FROM cars WHERE car_id = ? AND retired_ms IS NULL");
    c.bind(1, car_id);
    if (!c.step()) throw NotFound("no active car '" + car_id + "'");
  }
  db::Statement r(*writer_, "UPDATE devices SET revoked_ms = ? WHERE car_id = ? AND revoked_ms IS NULL");
  r.bind(1, d.created_ms).bind(2, car_id).run();
  db::Statement s(*writer_, "INSERT INTO devices(device_id, car_id, token_sha256, created_ms, expires_ms) VALUES (?,?,?,?,?)");
  s.bind(1, d.device_id).bind(2, car_id).bind(3, crypto::sha256_hex(token)).bind(4, d.created_ms);
  if (expires_ms)
    s.bind(5, *expires_ms);
  else
    s.bind_null(5);
  s.run();
  tx.commit();
  return {d, token};
}

std::optional<DeviceRow> Store::device_by_token(const std::string& token) {
  const std::string h = crypto::sha256_hex(token);
  auto lease = read();
  {
    db::Statement s(*lease, std::string(kDeviceSelect) + " WHERE token_sha256 = ? AND revoked_ms IS NULL");
    s.bind(1, h);
    if (s.step()) return device_from(s);
  }
  // A token replaced by rotate_device_token, within its grace.
  db::Statement s(*lease, std::string(kDeviceSelect) + " WHERE previous_token_sha256 = ? AND previous_token_until_ms > ? AND revoked_ms IS NULL");
  s.bind(1, h).bind(2, utc_now_ms());
  if (!s.step()) return std::nullopt;
  return device_from(s);
}

std::pair<DeviceRow, std::string> Store::rotate_device_token(const std::string& device_id, std::optional<std::int64_t> expires_ms,
                                                             std::int64_t previous_until_ms) {
  const std::string token = crypto::random_token(32);
  std::lock_guard l(write_mu_);
  db::Transaction tx(*writer_);
  std::optional<std::int64_t> old_expires;
  {
    db::Statement c(*writer_, "SELECT expires_ms FROM devices WHERE device_id = ? AND revoked_ms IS NULL");
    c.bind(1, device_id);
    if (!c.step()) throw NotFound("no active device '" + device_id + "'");
    if (!c.is_null(0)) old_expires = c.int64(0);
  }
  // The old token never outlives its own expiry; a grace that has ended already drops it now
  // (NULL: no previous token). SET's right-hand token_sha256 is the row's old token.
  const std::int64_t until = old_expires ? std::min(previous_until_ms, *old_expires) : previous_until_ms;
  db::Statement s(*writer_,
                  "UPDATE devices SET previous_token_sha256 = CASE WHEN ?1 IS NULL THEN NULL ELSE token_sha256 END, "
                  "previous_token_until_ms = ?1, token_sha256 = ?2, expires_ms = ?3 WHERE device_id = ?4");
  if (until > utc_now_ms())
    s.bind(1, until);
  else
    s.bind_null(1);
  s.bind(2, crypto::sha256_hex(token));
  if (expires_ms)
    s.bind(3, *expires_ms);
  else
    s.bind_null(3);
  s.bind(4, device_id).run();
  tx.commit();
  db::Statement r(*writer_, std::string(kDeviceSelect) + " WHERE device_id = ?");
  r.bind(1, device_id);
  r.step();
  return {device_from(r), token};
}

std::vector<DeviceRow> Store::devices_of_car(const std::string& car_id) {
  auto lease = read();
  db::Statement s(*lease, std::string(kDeviceSelect) + " WHERE car_id = ? ORDER BY created_ms");
  s.bind(1, car_id);
  std::vector<DeviceRow> out;
  while (s.step()) out.push_back(device_from(s));
  return out;
}

void Store::touch_device(const std::string& device_id, std::int64_t now, const DeviceHealth& h) {
  std::lock_guard l(write_mu_);
  touch_device_locked(device_id, now, h);
}

void Store::touch_device_locked(const std::string& device_id, std::int64_t now, const DeviceHealth& h) {
  db::Statement s(*writer_,
                  "UPDATE devices SET last_seen_ms = ?, agent_version = COALESCE(?, agent_version), "
                  "spool_depth = COALESCE(?, spool_depth), drops = COALESCE(?, drops), uptime_s = COALESCE(?, uptime_s), "
                  "sensor_status = COALESCE(?, sensor_status), dropped_samples = COALESCE(?, dropped_samples), "
                  "cpu_temp_c = COALESCE(?, cpu_temp_c), clock_offset_ms = COALESCE(?, clock_offset_ms), "
                  "clock_synced = COALESCE(?, clock_synced) WHERE device_id = ?");
  s.bind(1, now);
  if (h.agent_version.empty()) s.bind_null(2);
  else s.bind(2, h.agent_version);
  if (h.spool_depth < 0) s.bind_null(3);
  else s.bind(3, h.spool_depth);
  if (h.drops < 0) s.bind_null(4);
  else s.bind(4, h.drops);
  if (h.uptime_s < 0) s.bind_null(5);
  else s.bind(5, h.uptime_s);
  if (h.sensor_status.empty()) s.bind_null(6);
  else s.bind(6, h.sensor_status);
  if (h.dropped_samples < 0) s.bind_null(7);
  else s.bind(7, h.dropped_samples);
  if (h.cpu_temp_c) s.bind(8, *h.cpu_temp_c);
  else s.bind_null(8);
  if (h.clock_offset_ms) s.bind(9, *h.clock_offset_ms);
  else s.bind_null(9);
  if (h.clock_synced) s.bind(10, static_cast<std::int64_t>(*h.clock_synced));
  else s.bind_null(10);
  s.bind(11, device_id).run();
}

void Store::update_car(const std::string& car_id, const std::string& label, const std::string& car_class) {
  std::lock_guard l(write_mu_);
  db::Statement c(*writer_, "SELECT retired_ms, car_class, calibration IS NOT NULL FROM cars WHERE car_id = ?");
  c.bind(1, car_id);
  if (!c.step()) throw NotFound("no car '" + car_id + "'");
  if (!c.is_null(0)) throw Invalid("car '" + car_id + "' is retired");
  // (Used as it stands, the old class's calibration would make every estimate of the car fail.)
  if (!car_class.empty() && car_class != c.text(1) && c.int64(2) != 0)
    throw Invalid("car '" + car_id + "' is calibrated for class '" + c.text(1) + "'; remove its calibration (DELETE /api/v1/cars/" + car_id +
                  "/calibration) before changing its class");
  db::Statement s(*writer_, "UPDATE cars SET label = COALESCE(NULLIF(?, ''), label), car_class = COALESCE(NULLIF(?, ''), car_class) WHERE car_id = ?");
  s.bind(1, label).bind(2, car_class).bind(3, car_id).run();
}

void Store::retire_car(const std::string& car_id) {
  std::lock_guard l(write_mu_);
  db::Transaction tx(*writer_);
  const std::int64_t now = utc_now_ms();
  db::Statement s(*writer_, "UPDATE cars SET retired_ms = COALESCE(retired_ms, ?) WHERE car_id = ?");
  s.bind(1, now).bind(2, car_id).run();
  if (writer_->changes() != 1) throw NotFound("no car '" + car_id + "'");
  db::Statement d(*writer_, "UPDATE devices SET revoked_ms = ? WHERE car_id = ? AND revoked_ms IS NULL");
  d.bind(1, now).bind(2, car_id).run();
  db::Statement t(*writer_, "DELETE FROM train_cars WHERE car_id = ?");
  t.bind(1, car_id).run();
  tx.commit();
}

void Store::revoke_device(const std::string& device_id) {
  std::lock_guard l(write_mu_);
  db::Statement s(*writer_, "UPDATE devices SET revoked_ms = COALESCE(revoked_ms, ?) WHERE device_id = ?");
  s.bind(1, utc_now_ms()).bind(2, device_id).run();
  if (writer_->changes() != 1) throw NotFound("no device '" + device_id + "'");
}

std::vector<DeviceRow> Store::devices() {
  auto lease = read();
  db::Statement s(*lease, std::string(kDeviceSelect) + " ORDER BY car_id, created_ms");
  std::vector<DeviceRow> out;
  while (s.step()) out.push_back(device_from(s));
  return out;
}

}  // namespace paxsense::server
