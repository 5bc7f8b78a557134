#pragma once
// The agent's durable store-and-forward spool: SQLite in WAL mode, synchronous=FULL, in
// spool_dir/spool.db. A summary is made only once append() has returned: it is then on disk
// and survives kill -9 and power loss. Uploaded summaries are removed once the server has
// acknowledged them; a summary the server refuses for good (a 4xx other than 408/429) is
// quarantined (kept, not retried) with the reason.
//
// Bounded: beyond max_records pending summaries the oldest are deleted and counted in
// drops() (persisted), never silently. With max_bytes, the file never grows past it (SQLite's
// max_page_count, so a full SD card behaves the same): a summary that cannot be stored — that
// cap, a full disk, an I/O error — is counted as dropped too (in memory until the next store
// succeeds, then persisted with it) and the agent carries on. The next seq and ride_seq are persisted in the same
// transaction as the summary that used the previous ones, so numbering never repeats across
// restarts. Thread-safe (one internal mutex).

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/db/sqlite.hpp"

namespace paxsense::agent {

struct SpoolRecord {
  std::uint64_t seq = 0;
  std::vector<std::uint8_t> wire;
};

class Spool {
 public:
  // Opens or creates spool_dir/spool.db. Throws std::runtime_error on failure (a corrupt file
  // is reported with its path).
  Spool(const std::string& spool_dir, std::int64_t max_records, std::int64_t max_bytes = 0);

  // Stores one encoded summary and the counters to resume from. False when it could not be
  // stored (nothing is; the summary is counted in drops(), last_error() says why).
  bool append(std::uint64_t seq, const std::vector<std::uint8_t>& wire, std::uint64_t next_seq, std::uint32_t next_ride_seq);
  std::string last_error();
  // Oldest pending (not quarantined) records, at most n.
  std::vector<SpoolRecord> peek(std::size_t n);
  void remove(const std::vector<std::uint64_t>& seqs);
  void quarantine(std::uint64_t seq, const std::string& reason);

  std::int64_t depth();
  std::int64_t drops();
  std::int64_t quarantined();
  std::uint64_t next_seq();
  std::uint32_t next_ride_seq();

 private:
  std::int64_t meta(const std::string& key, std::int64_t def);
  void set_meta(const std::string& key, std::int64_t v);
  std::mutex mu_;
  std::unique_ptr<db::Database> db_;
  std::int64_t max_records_;
  std::int64_t unsaved_drops_ = 0;  // summaries that could not be stored, not yet in meta
  std::string last_error_;
};

}  // namespace paxsense::agent
