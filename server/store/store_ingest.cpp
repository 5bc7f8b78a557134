// Ingest in the store: summaries (with the device's health and the estimates in one group
// commit), the lookups of stored summaries and estimates, retention, and the deletion of interim
// summaries their ride's final summary superseded.
#include <algorithm>
#include <limits>
#include <set>
#include <span>

#include "common/summary/codec.hpp"
#include "server/store/read_lease.hpp"
#include "server/store/store.hpp"

namespace paxsense::server {

namespace {

// Whether the ride's device stores, among its next summaries after seq (in seq order, up to the
// first of another ride, at most Store::kRideProbe), the ride's final summary. (A ride is its
// RideKey: an agent restarted during a ride numbers its next ride as the one cut short, whose
// final summary never comes.) `next` prepared from kNextOfDevice.
constexpr const char* kNextOfDevice =
    "SELECT ride_seq, ride_start_ms, final FROM summaries WHERE device_id = ? AND seq > ? ORDER BY seq LIMIT ?";
bool final_stored_after(db::Statement& next, const RideKey& ride, std::int64_t seq) {
  next.reset();
  next.bind(1, ride.device_id).bind(2, seq).bind(3, Store::kRideProbe);
  while (next.step()) {
    const RideKey of_next{ride.device_id, static_cast<std::uint32_t>(next.int64(0)), next.int64(1)};
    if (of_next != ride) return false;  // another ride: this one's final never came
    if (next.int64(2) != 0) return true;
  }
  return false;
}

std::optional<StoredSummary> summary_from(db::Statement& s) {
  if (!s.step()) return std::nullopt;
  StoredSummary out;
  const auto wire = s.blob(0);
  out.summary = decode_summary(std::span<const std::uint8_t>(wire));
  out.received_ms = s.int64(1);
  return out;
}

}  // namespace

std::vector<IngestResult> Store::insert_summaries(const std::string& device_id, const std::vector<PsdSummary>& batch,
                                                  const std::vector<std::vector<std::uint8_t>>& wire, std::int64_t now,
                                                  const DeviceHealth* health, const std::vector<EstimateRow>* estimates) {
  std::vector<IngestResult> out;
  ingest_group_->run([&] {
    out.clear();
    out.reserve(batch.size());
    LatestIds latest;
    db::Statement ins(*writer_,
                      "INSERT INTO summaries(device_id, seq, car_id, ride_seq, final, ride_start_ms, ride_end_ms, received_ms, "
                      "n_avg, rms_mps2, wire) VALUES (?,?,?,?,?,?,?,?,?,?,?) ON CONFLICT(device_id, seq) DO NOTHING");
    db::Statement next(*writer_, kNextOfDevice);
    for (std::size_t i = 0; i < batch.size(); ++i) {
      const PsdSummary& s = batch[i];
      // An interim summary sent again after its ride's final summary (and the interim's deletion,
      // delete_superseded_interims) is a duplicate, as it was before that deletion. For one sent
      // the first time there is no later summary: one index seek.
      if (!s.final && final_stored_after(next, RideKey{device_id, s.ride_seq, s.ride_start_ms}, static_cast<std::int64_t>(s.seq))) {
        out.push_back(IngestResult::kDuplicate);
        continue;
      }
      // (Strings and the wire bytes bound in place: the batch outlives the step and reset below.)
      ins.bind_static(1, device_id).bind(2, static_cast<std::int64_t>(s.seq)).bind_static(3, s.car_id).bind(4, static_cast<std::int64_t>(s.ride_seq));
      ins.bind(5, s.final ? 1 : 0).bind(6, s.ride_start_ms).bind(7, s.ride_end_ms).bind(8, now);
      ins.bind(9, static_cast<std::int64_t>(s.n_avg)).bind(10, s.rms_mps2).bind_blob_static(11, wire[i].data(), wire[i].size());
      ins.run();
      const bool stored = writer_->changes() == 1;
      out.push_back(stored ? IngestResult::kStored : IngestResult::kDuplicate);
      if (stored) latest.note(s.car_id, writer_->last_insert_rowid());
      ins.reset();
    }
    latest.write(*this, "summary_id");
    add_summary_rows(static_cast<std::int64_t>(std::count(out.begin(), out.end(), IngestResult::kStored)));
    if (health) touch_device_locked(device_id, now, *health);
    if (estimates) {
      std::set<std::uint64_t> stored;
      for (std::size_t i = 0; i < batch.size(); ++i)
        if (out[i] == IngestResult::kStored) stored.insert(batch[i].seq);
      insert_estimates_locked(*estimates, &stored);
    }
  });
  return out;
}

std::optional<StoredSummary> Store::latest_summary(const std::string& car_id) {
  auto lease = read();
  // The latest received: a device uploads its rides in order (its spool drains oldest first).
  // car_latest names it; the car_id test keeps a row id that retention freed and a later summary
  // of another car reused from being taken for this car's.
  db::Statement s(*lease, "SELECT s.wire, s.received_ms FROM car_latest l JOIN summaries s ON s.id = l.summary_id AND s.car_id = l.car_id "
                          "WHERE l.car_id = ?");
  s.bind(1, car_id);
  return summary_from(s);
}

std::set<std::uint64_t> Store::stored_seqs(const std::string& device_id, const std::vector<std::uint64_t>& seqs) {
  std::set<std::uint64_t> out;
  if (seqs.empty()) return out;
  const auto [lo, hi] = std::minmax_element(seqs.begin(), seqs.end());
  auto lease = read();
  // Seqs are stored as SQLite integers (two's complement above 2^63 - 1), so a range is only
  // taken below that.
  constexpr auto kMaxRange = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  if (*hi <= kMaxRange && *hi - *lo < 4 * seqs.size()) {
    db::Statement s(*lease, "SELECT seq FROM summaries WHERE device_id = ? AND seq BETWEEN ? AND ?");
    s.bind(1, device_id).bind(2, static_cast<std::int64_t>(*lo)).bind(3, static_cast<std::int64_t>(*hi));
    while (s.step()) out.insert(static_cast<std::uint64_t>(s.int64(0)));
    return out;
  }
  db::Statement s(*lease, "SELECT 1 FROM summaries WHERE device_id = ? AND seq = ?");
  for (const std::uint64_t q : seqs) {
    s.reset();
    s.bind(1, device_id).bind(2, static_cast<std::int64_t>(q));
    if (s.step()) out.insert(q);
  }
  return out;
}

std::optional<StoredSummary> Store::summary(const std::string& car_id, std::uint64_t seq) {
  auto lease = read();
  // Through the car's devices (a replaced device's seqs start again), newest first. "+s.car_id":
  // the check without the (car_id, ride_end_ms) index, which would read all of the car's rows.
  db::Statement s(*lease,
                  "SELECT s.wire, s.received_ms FROM devices d JOIN summaries s ON s.device_id = d.device_id AND s.seq = ?2 "
                  "WHERE d.car_id = ?1 AND +s.car_id = ?1 ORDER BY s.id DESC LIMIT 1");
  s.bind(1, car_id).bind(2, static_cast<std::int64_t>(seq));
  return summary_from(s);
}

void Store::insert_estimate(const EstimateRow& e) { insert_estimates({e}); }

void Store::insert_estimates(const std::vector<EstimateRow>& rows) {
  std::lock_guard l(write_mu_);
  db::Transaction tx(*writer_);
  insert_estimates_locked(rows, nullptr);
  tx.commit();
}

void Store::insert_estimates_locked(const std::vector<EstimateRow>& rows, const std::set<std::uint64_t>* only_seqs) {
  db::Statement s(*writer_,
                  "INSERT INTO estimates(car_id, device_id, seq, ride_seq, final, ride_start_ms, ride_end_ms, computed_ms, passengers,"
                  " passengers_low, passengers_high, load_percent, occupancy_status, speed_kmh, n_avg, deviance_per_bin, poor_fit)"
                  " VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?) ON CONFLICT(device_id, seq) DO NOTHING");
  LatestIds latest;
  for (const EstimateRow& e : rows) {
    if (only_seqs && !only_seqs->count(e.seq)) continue;
    s.reset();
    // (Strings bound in place: the rows outlive the step; the next reset comes first.)
    s.bind_static(1, e.car_id).bind_static(2, e.device_id).bind(3, static_cast<std::int64_t>(e.seq)).bind(4, static_cast<std::int64_t>(e.ride_seq));
    s.bind(5, e.final ? 1 : 0).bind(6, e.ride_start_ms).bind(7, e.ride_end_ms).bind(8, e.computed_ms).bind(9, e.passengers);
    s.bind(10, e.passengers_low).bind(11, e.passengers_high).bind(12, e.load_percent).bind_static(13, e.occupancy_status);
    s.bind(14, e.speed_kmh).bind(15, static_cast<std::int64_t>(e.n_avg));
    if (e.deviance_per_bin)
      s.bind(16, *e.deviance_per_bin);
    else
      s.bind_null(16);
    s.bind(17, e.poor_fit ? 1 : 0).run();
    if (writer_->changes() == 1) latest.note(e.car_id, writer_->last_insert_rowid());
  }
  latest.write(*this, "estimate_id");
}

void Store::add_summary_rows(std::int64_t n) {
  if (n == 0) return;
  db::Statement s(*writer_, "UPDATE row_counts SET n = n + ? WHERE name = 'summaries'");
  s.bind(1, n).run();
}

void Store::LatestIds::note(const std::string& car_id, std::int64_t id) {
  // Rows are inserted in id order, so the last one inserted for a car is its latest.
  for (auto& [c, i] : ids)
    if (c == car_id) {
      i = id;
      return;
    }
  ids.emplace_back(car_id, id);
}

void Store::LatestIds::write(Store& st, const char* column) const {
  if (ids.empty()) return;
  db::Statement s(*st.writer_, std::string("INSERT INTO car_latest(car_id, ") + column + ") VALUES (?, ?) ON CONFLICT(car_id) DO UPDATE SET " +
                                   column + " = excluded." + column);
  for (const auto& [c, i] : ids) {
    s.reset();
    s.bind(1, c).bind(2, i).run();
  }
}

namespace {
const char* kEstimateSelect =
    "SELECT car_id, device_id, seq, ride_seq, final, ride_start_ms, ride_end_ms, computed_ms, passengers, passengers_low,"
    " passengers_high, load_percent, occupancy_status, speed_kmh, n_avg, deviance_per_bin, poor_fit FROM estimates";
EstimateRow estimate_from(db::Statement& s) {
  EstimateRow e;
  e.car_id = s.text(0);
  e.device_id = s.text(1);
  e.seq = static_cast<std::uint64_t>(s.int64(2));
  e.ride_seq = static_cast<std::uint32_t>(s.int64(3));
  e.final = s.int64(4) != 0;
  e.ride_start_ms = s.int64(5);
  e.ride_end_ms = s.int64(6);
  e.computed_ms = s.int64(7);
  e.passengers = s.real(8);
  e.passengers_low = s.real(9);
  e.passengers_high = s.real(10);
  e.load_percent = s.real(11);
  e.occupancy_status = s.text(12);
  e.speed_kmh = s.real(13);
  e.n_avg = static_cast<std::uint32_t>(s.int64(14));
  if (!s.is_null(15)) e.deviance_per_bin = s.real(15);
  e.poor_fit = s.int64(16) != 0;
  return e;
}
}  // namespace

std::optional<EstimateRow> Store::latest_estimate(const std::string& car_id) {
  auto lease = read();
  // The car_id test: retention may have deleted the row car_latest names (an interim summary's
  // estimate) and a later estimate of another car taken its id.
  db::Statement s(*lease, std::string(kEstimateSelect) + " WHERE id = (SELECT estimate_id FROM car_latest WHERE car_id = ?1) AND car_id = ?1");
  s.bind(1, car_id);
  if (!s.step()) return std::nullopt;
  return estimate_from(s);
}

std::optional<EstimateRow> Store::estimate(const std::string& car_id, std::uint64_t seq) {
  auto lease = read();
  // As summary(car, seq): through the car's devices, the car_id check off the index.
  db::Statement s(*lease, std::string(kEstimateSelect) +
                              " WHERE id = (SELECT e.id FROM devices d JOIN estimates e ON e.device_id = d.device_id AND e.seq = ?2"
                              " WHERE d.car_id = ?1 AND +e.car_id = ?1 ORDER BY e.id DESC LIMIT 1)");
  s.bind(1, car_id).bind(2, static_cast<std::int64_t>(seq));
  if (!s.step()) return std::nullopt;
  return estimate_from(s);
}

std::vector<EstimateRow> Store::estimates(const std::string& car_id, std::int64_t since, std::int64_t until, int limit, bool final_only) {
  auto lease = read();
  db::Statement s(*lease, std::string(kEstimateSelect) + " WHERE car_id = ? AND ride_end_ms >= ? AND ride_end_ms <= ?" +
                              (final_only ? " AND final = 1" : "") + " ORDER BY ride_end_ms DESC, id DESC LIMIT ?");
  s.bind(1, car_id).bind(2, since).bind(3, until).bind(4, limit);
  std::vector<EstimateRow> out;
  while (s.step()) out.push_back(estimate_from(s));
  return out;
}

std::int64_t Store::delete_summaries_received_before(std::int64_t cutoff_ms) {
  // Row ids follow the order of receipt (rows are inserted under the writer lock as they come),
  // so the rows to delete are the ids below the first one received at or after the cutoff: found
  // on a reader connection (the writer goes on meanwhile) by reading the table in id order from
  // its oldest row (only what is deleted, plus one), then deleted by id range in chunks, the
  // writer lock released between chunks so that ingest waits for one chunk at most, never for a
  // scan of the table. The bound stays right while the writer adds rows, and rows that
  // delete_superseded_interims deletes meanwhile only leave holes, which a chunk steps over. A row
  // received a millisecond out of order behind a newer one is deleted with the next pass that
  // reaches it.
  std::int64_t end = 0;
  {
    auto lease = read();
    db::Statement s(*lease, "SELECT id FROM summaries WHERE received_ms >= ? ORDER BY id LIMIT 1");
    s.bind(1, cutoff_ms);
    if (s.step()) {
      end = s.int64(0);
    } else {
      db::Statement m(*lease, "SELECT COALESCE(MAX(id), 0) + 1 FROM summaries");
      m.step();
      end = m.int64(0);
    }
  }
  std::int64_t deleted = 0;
  for (;;) {
    std::lock_guard l(write_mu_);
    db::Transaction tx(*writer_);
    // received_ms too: once the table has emptied, a new summary may take a low id again.
    db::Statement s(*writer_,
                    "DELETE FROM summaries WHERE id < ?1 AND id < (SELECT MIN(id) FROM summaries) + ?2 AND received_ms < ?3");
    s.bind(1, end).bind(2, static_cast<std::int64_t>(kRetentionChunk)).bind(3, cutoff_ms).run();
    const int n = writer_->changes();
    add_summary_rows(-n);
    tx.commit();
    deleted += n;
    if (n == 0) return deleted;
  }
}

std::int64_t Store::delete_superseded_interims() {
  // Which rows to delete is read on a reader connection (ingest goes on meanwhile), a chunk at a
  // time in id order from the index of interim summaries, each interim's ride looked up in the
  // device's next summaries through (device_id, seq). A final summary, once stored, is deleted
  // only by retention, which deletes the older interims too, so what a chunk read stays true
  // until it is deleted; and the row with the highest id is never one of them (its final summary
  // came after it), so no row id is taken again.
  std::int64_t deleted = 0, after = 0;
  std::vector<std::int64_t> ids;
  for (;;) {
    ids.clear();
    std::size_t seen = 0;
    {
      auto lease = read();
      db::Statement list(*lease,
                         "SELECT id, device_id, seq, ride_seq, ride_start_ms FROM summaries INDEXED BY summaries_interim "
                         "WHERE final = 0 AND id > ? ORDER BY id LIMIT ?");
      db::Statement next(*lease, kNextOfDevice);
      list.bind(1, after).bind(2, static_cast<std::int64_t>(kInterimChunk));
      while (list.step()) {
        ++seen;
        after = list.int64(0);
        const std::string device = list.text(1);
        if (final_stored_after(next, RideKey{device, static_cast<std::uint32_t>(list.int64(3)), list.int64(4)}, list.int64(2))) ids.push_back(after);
      }
    }
    if (!ids.empty()) {
      std::lock_guard l(write_mu_);
      db::Transaction tx(*writer_);
      db::Statement del(*writer_, "DELETE FROM summaries WHERE id = ? AND final = 0");
      std::int64_t n = 0;
      for (const std::int64_t id : ids) {
        del.reset();
        del.bind(1, id).run();
        n += writer_->changes();
      }
      add_summary_rows(-n);
      tx.commit();
      deleted += n;
    }
    if (seen < kInterimChunk) return deleted;
  }
}

std::int64_t Store::delete_interim_estimates_computed_before(std::int64_t cutoff_ms) {
  // Estimates are inserted as they are computed, so in id order their computed_ms rises (a row a
  // little out of order is deleted by a later pass). Read on a reader connection, deleted under
  // the writer lock a chunk at a time.
  std::int64_t deleted = 0;
  std::vector<std::int64_t> ids;
  for (;;) {
    ids.clear();
    bool more = false;
    {
      auto lease = read();
      db::Statement s(*lease, "SELECT id, computed_ms FROM estimates INDEXED BY estimates_interim WHERE final = 0 ORDER BY id");
      while (s.step()) {
        if (s.int64(1) >= cutoff_ms) break;
        if (ids.size() == kRetentionChunk) {
          more = true;
          break;
        }
        ids.push_back(s.int64(0));
      }
    }
    if (ids.empty()) return deleted;
    {
      std::lock_guard l(write_mu_);
      db::Transaction tx(*writer_);
      db::Statement del(*writer_, "DELETE FROM estimates WHERE id = ? AND final = 0");
      for (const std::int64_t id : ids) {
        del.reset();
        del.bind(1, id).run();
        deleted += writer_->changes();
      }
      tx.commit();
    }
    if (!more) return deleted;
  }
}

}  // namespace paxsense::server
