#pragma once
// The fleet store: cars, devices, API keys, trains and summaries in SQLite.
//
// Thread-safety: every method may be called from any thread; writes are serialised on one
// writer connection, reads use a small pool of read-only connections (WAL lets them run beside
// the writer). Errors: NotFound / Conflict / Invalid for domain failures (mapped to 404 / 409
// / 400 by the API), db::SqliteError for the database itself.
// Durability: WAL with synchronous=FULL, so a write that returned is on disk even across a
// power cut; the API acknowledges a summary only after insert_summaries() returned.

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "common/db/sqlite.hpp"
#include "common/db/wal_checkpointer.hpp"
#include "common/summary/ride_key.hpp"
#include "common/summary/summary.hpp"
#include "server/store/commit_group.hpp"

namespace paxsense::server {

class NotFound : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
class Conflict : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
class Invalid : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CarRow {
  std::string car_id, label, car_class;
  std::int64_t created_ms = 0;
  std::optional<std::int64_t> retired_ms;
  std::optional<std::string> train_id;
  std::optional<int> position;
  std::optional<std::string> calibration;  // JSON, when the car has been calibrated
};

struct DeviceRow {
  std::string device_id, car_id;
  std::int64_t created_ms = 0;
  std::optional<std::int64_t> revoked_ms, last_seen_ms;
  std::optional<std::string> agent_version;
  std::optional<std::int64_t> spool_depth, drops;
  std::optional<std::int64_t> expires_ms;  // the token is refused from then on
  std::optional<std::int64_t> uptime_s, dropped_samples;
  std::optional<std::string> sensor_status;
  std::optional<double> cpu_temp_c;
  std::optional<std::int64_t> clock_offset_ms;  // the device's clock minus the server's at its last upload
  std::optional<bool> clock_synced;
  std::optional<std::int64_t> previous_token_until_ms;  // the token it replaced works until then (rotate_device_token)
};

enum class Role { kViewer, kAdmin };
// As the api_keys table and the API write it: "viewer", "admin" (anything else reads as viewer).
inline const char* role_name(Role r) { return r == Role::kAdmin ? "admin" : "viewer"; }
inline Role role_from_name(const std::string& name) { return name == "admin" ? Role::kAdmin : Role::kViewer; }

struct ApiKeyRow {
  std::string key_id, label;
  Role role = Role::kViewer;
  std::optional<std::int64_t> expires_ms;  // the key is refused from then on
  std::int64_t created_ms = 0;             // (api_keys() only)
  std::optional<std::int64_t> revoked_ms;  // (api_keys() only)
  std::optional<std::int64_t> last_used_ms;  // when a request last authenticated with it (touch_api_key)
};

struct StoredSummary {
  PsdSummary summary;
  std::int64_t received_ms = 0;
};

struct TrainRow {
  std::string train_id;
  std::vector<std::string> cars;  // in the direction of travel
  std::int64_t updated_ms = 0;
};

enum class IngestResult { kStored, kDuplicate };

struct EstimateRow {
  std::string car_id, device_id;
  std::uint64_t seq = 0;
  std::uint32_t ride_seq = 0;
  bool final = false;
  std::int64_t ride_start_ms = 0, ride_end_ms = 0, computed_ms = 0;
  double passengers = 0, passengers_low = 0, passengers_high = 0, load_percent = 0, speed_kmh = 0;
  std::string occupancy_status;
  std::uint32_t n_avg = 0;
  // How well the model explained the spectrum (Estimate::deviance_per_bin; nullopt for estimates
  // stored before schema 13) and whether the estimator flagged it (Estimate::poor_fit).
  std::optional<double> deviance_per_bin;
  bool poor_fit = false;

  RideKey ride() const { return {device_id, ride_seq, ride_start_ms}; }  // (refers to device_id)
};

// From an upload's headers; empty / negative / nullopt: not sent (the stored value stays).
struct DeviceHealth {
  std::string agent_version;
  std::int64_t spool_depth = -1;
  std::int64_t drops = -1;
  std::int64_t uptime_s = -1;
  std::int64_t dropped_samples = -1;
  std::string sensor_status;
  std::optional<double> cpu_temp_c;
  std::optional<std::int64_t> clock_offset_ms;  // the device's clock minus the server's as the upload arrived
  std::optional<bool> clock_synced;             // its kernel's word on that clock
};

class Store {
 public:
  // Opens (creating if needed) and migrates the database. ":memory:" for tests.
  explicit Store(const std::string& path);
  ~Store();

  // One read transaction for a request's several reads. While a ReadScope is open on a thread,
  // the store's reads on that thread share one connection and one snapshot, that of the scope's
  // first read. Otherwise each read takes a connection and a transaction of its own, and under
  // continuous ingest each new read transaction starts with an empty page cache (SQLite drops a
  // connection's cache when the database changed since its last transaction), so an upload's
  // four lookups read their B-tree pages four times. Reads in a scope do not see commits made
  // after its first read, writes are not affected, and a scope held long keeps the WAL from
  // starting over: open it for a few lookups, then end() it. For ":memory:" it does nothing.
  // Scopes do not nest (std::logic_error).
  class ReadScope {
   public:
    explicit ReadScope(Store& s);
    ~ReadScope();
    ReadScope(const ReadScope&) = delete;
    ReadScope& operator=(const ReadScope&) = delete;
    void end();

   private:
    friend class Store;
    Store& s_;
    std::unique_ptr<db::Database> db_;
  };

  // Cars
  CarRow create_car(const std::string& car_id, const std::string& label, const std::string& car_class);
  std::optional<CarRow> car(const std::string& car_id);
  std::vector<CarRow> cars();
  void set_calibration(const std::string& car_id, const std::string& calibration_json);
  // Removes the car's calibration (its estimates go back to the class's model); false when it
  // had none. NotFound.
  bool clear_calibration(const std::string& car_id);
  // Updates label and/or class (empty: unchanged). NotFound; Invalid for a retired car, and for
  // a new class on a calibrated car (a calibration holds for the class it was fitted on).
  void update_car(const std::string& car_id, const std::string& label, const std::string& car_class);
  // Retires a car: marks it, revokes its devices, takes it out of its train. NotFound.
  void retire_car(const std::string& car_id);
  // Revokes a device token. NotFound.
  void revoke_device(const std::string& device_id);
  std::vector<DeviceRow> devices();

  // Devices: a new device for a car revokes the car's previous one. Returns {device, token}.
  // Lookups by token return expired devices too (expires_ms says so); revoked ones never.
  std::pair<DeviceRow, std::string> create_device(const std::string& car_id, std::optional<std::int64_t> expires_ms = std::nullopt);
  // By its token, or by the token it replaced while that one's grace lasts.
  std::optional<DeviceRow> device_by_token(const std::string& token);
  // A new token for an active device, which keeps its id (its spooled and stored summaries stay
  // its own). The token it replaces goes on working until previous_until_ms (for the car's agent
  // to take the new one), never past that token's own expiry; a time not in the future ends it
  // at once. expires_ms: the new token's expiry (none: never). NotFound. Returns {device, token}.
  std::pair<DeviceRow, std::string> rotate_device_token(const std::string& device_id, std::optional<std::int64_t> expires_ms,
                                                        std::int64_t previous_until_ms);
  std::vector<DeviceRow> devices_of_car(const std::string& car_id);
  void touch_device(const std::string& device_id, std::int64_t now_ms, const DeviceHealth& h);

  // Records that a request authenticated with the key at now_ms.
  void touch_api_key(const std::string& key_id, std::int64_t now_ms);
  // API keys. create_api_key returns the key itself (shown once). api_key() returns an expired
  // key too (expires_ms says so); a revoked one never.
  std::string create_api_key(Role role, const std::string& label);
  std::optional<ApiKeyRow> api_key(const std::string& key);
  int api_key_count(Role role);
  std::string create_api_key_with_id(Role role, const std::string& label, std::string* key_id,
                                     std::optional<std::int64_t> expires_ms = std::nullopt);
  void revoke_api_key(const std::string& key_id);
  // Every key ever made, revoked ones included, oldest first (never the key or its hash).
  std::vector<ApiKeyRow> api_keys();

  // Trains: replaces the consist; every car must exist and not be in another train.
  TrainRow put_train(const std::string& train_id, const std::vector<std::string>& cars);
  std::optional<TrainRow> train(const std::string& train_id);
  std::vector<TrainRow> trains();
  void delete_train(const std::string& train_id);

  // Lines: a named set of trains. Every train must exist and be on no other line.
  struct LineRow {
    std::string line_id, name;
    std::vector<std::string> trains;
    std::int64_t updated_ms = 0;
  };
  LineRow put_line(const std::string& line_id, const std::string& name, const std::vector<std::string>& trains);
  std::optional<LineRow> line(const std::string& line_id);
  std::vector<LineRow> lines();
  // The line a train runs on, if any.
  std::optional<std::string> line_of_train(const std::string& train_id);

  // Summaries: all of a batch in one transaction, deduplicated by (device, seq), an interim summary
  // also when its ride's final summary is stored (delete_superseded_interims). With health,
  // the device's last-seen time and health (touch_device), and with estimates, the estimates of
  // the summaries this call stored (by seq; those of duplicates are dropped), go in the same
  // transaction. Concurrent uploads share a commit (CommitGroup): one fsync for all of them;
  // each call returns once its own data is committed.
  std::vector<IngestResult> insert_summaries(const std::string& device_id, const std::vector<PsdSummary>& batch,
                                             const std::vector<std::vector<std::uint8_t>>& wire, std::int64_t now_ms,
                                             const DeviceHealth* health = nullptr, const std::vector<EstimateRow>* estimates = nullptr);
  // The most recently received summary / computed estimate of a car.
  std::optional<StoredSummary> latest_summary(const std::string& car_id);
  // Of the device's seqs given, those already stored: a retried batch's duplicates, which need no
  // estimate. One range read on (device_id, seq) when the seqs lie close together (a batch from
  // the spool), else one lookup per seq: never more index entries read than a few per seq.
  std::set<std::uint64_t> stored_seqs(const std::string& device_id, const std::vector<std::uint64_t>& seqs);
  // The car's summary seq (the newest, if a replaced device used the same seq).
  std::optional<StoredSummary> summary(const std::string& car_id, std::uint64_t seq);
  // Summaries stored (one row of row_counts, not the table).
  std::int64_t summary_count();
  // The writer's WAL checkpoints (common/db/wal_checkpointer.hpp); none for ":memory:".
  std::optional<db::WalCheckpointStats> wal_checkpoints() const;

  // Estimates: one per summary (a repeat for the same device and seq is ignored).
  void insert_estimate(const EstimateRow& e);
  // Many in one transaction (one fsync).
  void insert_estimates(const std::vector<EstimateRow>& rows);
  std::optional<EstimateRow> latest_estimate(const std::string& car_id);
  // The estimate of the car's summary seq (the newest, if a replaced device used the same seq).
  std::optional<EstimateRow> estimate(const std::string& car_id, std::uint64_t seq);
  // Newest first, ride_end in [since_ms, until_ms], at most limit.
  // final_only: the estimates of final summaries alone, one a ride.
  std::vector<EstimateRow> estimates(const std::string& car_id, std::int64_t since_ms, std::int64_t until_ms, int limit,
                                     bool final_only = false);
  int schema_version();
  // The database's size (pages in use × page size; the WAL not counted), and a cap on it: writes
  // that would grow it past max_bytes fail with db::SqliteError::is_full(), as on a full disk,
  // until retention frees pages (freed pages are used again). Returns the cap in force, which
  // SQLite never sets below the current size; 0 removes it.
  std::int64_t database_bytes();
  std::int64_t set_max_bytes(std::int64_t max_bytes);
  // Retention: deletes summaries received before cutoff; returns how many. Reads only the rows it
  // deletes, in transactions of at most kRetentionChunk rows.
  std::int64_t delete_summaries_received_before(std::int64_t cutoff_ms);
  static constexpr std::size_t kRetentionChunk = 5000;
  // Interim summaries superseded by their ride's final summary, which holds the whole ride: deleted
  // (their estimates stay). An interim summary is superseded when the device's next summaries in
  // seq order, up to the first of another ride (another ride_seq or ride start; at most
  // kRideProbe of them), include the final one of its ride; a ride whose final summary never came
  // (an agent restarted during it) keeps its interims. One pass over the
  // interims stored (the index summaries_interim), read on a reader connection and deleted in
  // transactions of at most kInterimChunk rows, the writer lock released between them (each
  // deletion touches an index page of the device's and the car's: smaller chunks than
  // retention's, whose rows lie together); returns how many it deleted. insert_summaries() takes a superseded interim sent again (a retry of an
  // upload whose response was lost) for the duplicate it is.
  std::int64_t delete_superseded_interims();
  static constexpr int kRideProbe = 256;
  static constexpr std::size_t kInterimChunk = 1000;
  // Retention of interim summaries' estimates (what signage showed while a car moved; the final
  // summary's estimate, kept, holds the ride): deletes those computed before cutoff, in id order
  // from the oldest (the index estimates_interim; only what is deleted is read, plus one), in
  // transactions of at most kRetentionChunk rows; returns how many.
  std::int64_t delete_interim_estimates_computed_before(std::int64_t cutoff_ms);
  // Online backup of the database file at db_path into out_path (SQLite backup API).
  static void backup(const std::string& db_path, const std::string& out_path);

 private:
  void touch_device_locked(const std::string& device_id, std::int64_t now_ms, const DeviceHealth& h);  // write_mu_ held
  void insert_estimates_locked(const std::vector<EstimateRow>& rows, const std::set<std::uint64_t>* only_seqs);  // write_mu_ held
  void add_summary_rows(std::int64_t n);  // row_counts' count of summaries, in the writer's transaction (write_mu_ held)
  // The last row id inserted per car in one write, then stored as car_latest.<column>
  // (summary_id or estimate_id) with write_mu_ held.
  struct LatestIds {
    std::vector<std::pair<std::string, std::int64_t>> ids;
    void note(const std::string& car_id, std::int64_t id);
    void write(Store& st, const char* column) const;
  };
  class ReadLease;
  ReadLease read();
  // A read-only connection from the pool (or a new one), and back to it.
  std::unique_ptr<db::Database> take_reader();
  void give_back_reader(std::unique_ptr<db::Database> db);
  static thread_local ReadScope* scope_;  // this thread's open scope, if any
  std::string path_;
  std::mutex write_mu_;
  std::unique_ptr<db::Database> writer_;
  std::unique_ptr<CommitGroup> ingest_group_;
  std::unique_ptr<db::WalCheckpointer> checkpointer_;  // after writer_: destroyed before it
  std::mutex pool_mu_;
  std::vector<std::unique_ptr<db::Database>> pool_;
};

}  // namespace paxsense::server
