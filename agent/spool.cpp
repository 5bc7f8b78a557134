#include "agent/spool.hpp"

#include <algorithm>
#include <filesystem>

#include "common/util/time.hpp"

namespace paxsense::agent {

Spool::Spool(const std::string& dir, std::int64_t max_records, std::int64_t max_bytes) : max_records_(max_records) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("spool: cannot create '" + dir + "': " + ec.message());
  const std::string path = (std::filesystem::path(dir) / "spool.db").string();
  try {
    db::OpenOptions o;
    o.synchronous = "FULL";
    db_ = std::make_unique<db::Database>(path, o);
    db_->exec(
        "CREATE TABLE IF NOT EXISTS records (seq INTEGER PRIMARY KEY, wire BLOB NOT NULL, created_ms INTEGER NOT NULL,"
        " quarantined INTEGER NOT NULL DEFAULT 0, reason TEXT) STRICT;"
        "CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value INTEGER NOT NULL) STRICT;");
    if (max_bytes > 0) {
      const std::int64_t page = db::pragma_int(*db_, "page_size");
      db_->exec("PRAGMA max_page_count = " + std::to_string(std::max<std::int64_t>(8, max_bytes / page)));
    }
    db::Statement chk(*db_, "PRAGMA quick_check");
    if (chk.step() && chk.text(0) != "ok") throw std::runtime_error("integrity check failed: " + chk.text(0));
  } catch (const db::SqliteError& e) {
    throw std::runtime_error("spool '" + path + "': " + e.what());
  }
}

std::int64_t Spool::meta(const std::string& key, std::int64_t def) {
  db::Statement s(*db_, "SELECT value FROM meta WHERE key = ?");
  s.bind(1, key);
  return s.step() ? s.int64(0) : def;
}

void Spool::set_meta(const std::string& key, std::int64_t v) {
  db::Statement s(*db_, "INSERT INTO meta(key, value) VALUES (?, ?) ON CONFLICT(key) DO UPDATE SET value = excluded.value");
  s.bind(1, key).bind(2, v).run();
}

bool Spool::append(std::uint64_t seq, const std::vector<std::uint8_t>& wire, std::uint64_t next_seq, std::uint32_t next_ride_seq) {
  std::lock_guard l(mu_);
  try {
    db::Transaction tx(*db_);
    db::Statement ins(*db_, "INSERT INTO records(seq, wire, created_ms) VALUES (?, ?, ?)");
    ins.bind(1, static_cast<std::int64_t>(seq)).bind_blob(2, wire.data(), wire.size()).bind(3, utc_now_ms()).run();
    set_meta("next_seq", static_cast<std::int64_t>(next_seq));
    set_meta("next_ride_seq", next_ride_seq);
    // Oldest-first drop beyond the bound, counted; and the summaries that could not be stored.
    db::Statement cnt(*db_, "SELECT COUNT(*) FROM records WHERE quarantined = 0");
    cnt.step();
    const std::int64_t over = std::max<std::int64_t>(0, cnt.int64(0) - max_records_);
    if (over > 0) {
      db::Statement del(*db_, "DELETE FROM records WHERE seq IN (SELECT seq FROM records WHERE quarantined = 0 ORDER BY seq LIMIT ?)");
      del.bind(1, over).run();
    }
    if (over + unsaved_drops_ > 0) set_meta("drops", meta("drops", 0) + over + unsaved_drops_);
    tx.commit();
    unsaved_drops_ = 0;
    return true;
  } catch (const db::SqliteError& e) {
    ++unsaved_drops_;
    last_error_ = e.what();
    return false;
  }
}

std::string Spool::last_error() {
  std::lock_guard l(mu_);
  return last_error_;
}

std::vector<SpoolRecord> Spool::peek(std::size_t n) {
  std::lock_guard l(mu_);
  db::Statement s(*db_, "SELECT seq, wire FROM records WHERE quarantined = 0 ORDER BY seq LIMIT ?");
  s.bind(1, static_cast<std::int64_t>(n));
  std::vector<SpoolRecord> out;
  while (s.step()) out.push_back({static_cast<std::uint64_t>(s.int64(0)), s.blob(1)});
  return out;
}

void Spool::remove(const std::vector<std::uint64_t>& seqs) {
  std::lock_guard l(mu_);
  db::Transaction tx(*db_);
  db::Statement del(*db_, "DELETE FROM records WHERE seq = ?");
  for (auto q : seqs) {
    del.bind(1, static_cast<std::int64_t>(q)).run();
    del.reset();
  }
  tx.commit();
}

void Spool::quarantine(std::uint64_t seq, const std::string& reason) {
  std::lock_guard l(mu_);
  db::Statement s(*db_, "UPDATE records SET quarantined = 1, reason = ? WHERE seq = ?");
  s.bind(1, reason.substr(0, 500)).bind(2, static_cast<std::int64_t>(seq)).run();
}

std::int64_t Spool::depth() {
  std::lock_guard l(mu_);
  db::Statement s(*db_, "SELECT COUNT(*) FROM records WHERE quarantined = 0");
  s.step();
  return s.int64(0);
}

std::int64_t Spool::quarantined() {
  std::lock_guard l(mu_);
  db::Statement s(*db_, "SELECT COUNT(*) FROM records WHERE quarantined = 1");
  s.step();
  return s.int64(0);
}

std::int64_t Spool::drops() {
  std::lock_guard l(mu_);
  return meta("drops", 0) + unsaved_drops_;
}

std::uint64_t Spool::next_seq() {
  std::lock_guard l(mu_);
  return static_cast<std::uint64_t>(meta("next_seq", 1));
}

std::uint32_t Spool::next_ride_seq() {
  std::lock_guard l(mu_);
  return static_cast<std::uint32_t>(meta("next_ride_seq", 1));
}

}  // namespace paxsense::agent
