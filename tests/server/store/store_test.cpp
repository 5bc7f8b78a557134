#include "server/store/store.hpp"

#include <catch2/catch.hpp>
#include <filesystem>
#include <thread>

#include "common/summary/codec.hpp"
#include "server/store/migrations.hpp"
#include "support/flat_summary.hpp"
#include "support/temp_db.hpp"

using namespace paxsense;
using namespace paxsense::server;

namespace {
PsdSummary summary(const std::string& dev, const std::string& car, std::uint64_t seq) {
  return testing::flat_summary(dev, car, seq);
}
}  // namespace

TEST_CASE("store: cars, devices, keys, trains", "[store]") {
  Store st(":memory:");
  CHECK(st.schema_version() == latest_schema_version());
  st.create_car("c1", "Car 1", "metro-zhou2009");
  st.create_car("c2", "Car 2", "metro-zhou2009");
  CHECK_THROWS_AS(st.create_car("c1", "again", "metro-zhou2009"), Conflict);
  CHECK(st.cars().size() == 2);
  CHECK_FALSE(st.car("nope"));

  auto [d1, tok1] = st.create_device("c1");
  CHECK(tok1.size() >= 43);
  CHECK(st.device_by_token(tok1)->device_id == d1.device_id);
  CHECK_FALSE(st.device_by_token(tok1 + "x"));
  // A new device revokes the previous one of the car.
  auto [d2, tok2] = st.create_device("c1");
  CHECK_FALSE(st.device_by_token(tok1));
  CHECK(st.device_by_token(tok2)->car_id == "c1");
  CHECK_THROWS_AS(st.create_device("missing"), NotFound);

  const std::string admin = st.create_api_key(Role::kAdmin, "a");
  const std::string viewer = st.create_api_key(Role::kViewer, "v");
  CHECK(st.api_key(admin)->role == Role::kAdmin);
  CHECK(st.api_key(viewer)->role == Role::kViewer);
  CHECK_FALSE(st.api_key("pxk_unknown"));

  st.put_train("t1", {"c2", "c1"});
  auto t = st.train("t1");
  REQUIRE(t);
  CHECK(t->cars == std::vector<std::string>{"c2", "c1"});
  CHECK(st.car("c1")->position == 2);
  st.put_train("t1", {"c1"});  // replaced
  CHECK(st.train("t1")->cars == std::vector<std::string>{"c1"});
  CHECK_FALSE(st.car("c2")->train_id);
  CHECK_THROWS_AS(st.put_train("t2", {"c1"}), Conflict);
  CHECK_THROWS_AS(st.put_train("t2", {"zz"}), Invalid);
  CHECK_THROWS_AS(st.put_train("t2", {"c2", "c2"}), Invalid);
}

TEST_CASE("store: summaries are idempotent by device and seq", "[store]") {
  Store st(":memory:");
  st.create_car("c1", "Car 1", "metro-zhou2009");
  auto [dev, tok] = st.create_device("c1");
  std::vector<PsdSummary> batch{summary(dev.device_id, "c1", 1), summary(dev.device_id, "c1", 2)};
  std::vector<std::vector<std::uint8_t>> wire{encode_summary(batch[0]), encode_summary(batch[1])};
  auto r = st.insert_summaries(dev.device_id, batch, wire, 1);
  CHECK(r == std::vector<IngestResult>{IngestResult::kStored, IngestResult::kStored});
  r = st.insert_summaries(dev.device_id, batch, wire, 2);
  CHECK(r == std::vector<IngestResult>{IngestResult::kDuplicate, IngestResult::kDuplicate});
  CHECK(st.summary_count() == 2);
  CHECK(st.latest_summary("c1")->summary.seq == 2);
  CHECK(st.summary("c1", 1)->summary.ride_start_ms == batch[0].ride_start_ms);
  CHECK_FALSE(st.summary("c1", 9));
}

TEST_CASE("store: which of a batch's seqs the device has stored, close together or far apart", "[store]") {
  Store st(":memory:");
  st.create_car("c1", "Car 1", "metro-zhou2009");
  auto [dev, tok] = st.create_device("c1");
  auto [other, tok2] = st.create_device("c1");  // replaces dev; its seqs are its own
  const std::uint64_t big = (std::uint64_t{1} << 63) + 5;  // stored as a negative SQLite integer
  std::vector<PsdSummary> batch;
  std::vector<std::vector<std::uint8_t>> wire;
  for (std::uint64_t q : {std::uint64_t{3}, std::uint64_t{4}, std::uint64_t{6}, std::uint64_t{1000000}, big}) {
    batch.push_back(summary(dev.device_id, "c1", q));
    wire.push_back(encode_summary(batch.back()));
  }
  st.insert_summaries(dev.device_id, batch, wire, 1);
  // Close together: one range read.
  CHECK(st.stored_seqs(dev.device_id, {2, 3, 4, 5, 6, 7}) == std::set<std::uint64_t>{3, 4, 6});
  // Far apart (and across 2^63): one lookup per seq.
  CHECK(st.stored_seqs(dev.device_id, {3, 5, 1000000, big, big + 1}) == std::set<std::uint64_t>{3, 1000000, big});
  CHECK(st.stored_seqs(dev.device_id, {big}) == std::set<std::uint64_t>{big});
  CHECK(st.stored_seqs(other.device_id, {3, 4, 6}).empty());
  CHECK(st.stored_seqs(dev.device_id, {}).empty());
}

TEST_CASE("store: retention deletes old summaries and keeps estimates", "[store]") {
  Store st(":memory:");
  st.create_car("c1", "Car 1", "metro-zhou2009");
  auto [dev, tok] = st.create_device("c1");
  std::vector<PsdSummary> b1{summary(dev.device_id, "c1", 1)}, b2{summary(dev.device_id, "c1", 2)};
  st.insert_summaries(dev.device_id, b1, {encode_summary(b1[0])}, 1000);
  st.insert_summaries(dev.device_id, b2, {encode_summary(b2[0])}, 5000);
  EstimateRow e;
  e.car_id = "c1";
  e.device_id = dev.device_id;
  e.seq = 1;
  e.occupancy_status = "EMPTY";
  st.insert_estimate(e);
  CHECK(st.delete_summaries_received_before(2000) == 1);
  CHECK(st.summary_count() == 1);
  CHECK_FALSE(st.summary("c1", 1));
  CHECK(st.latest_estimate("c1"));
}

TEST_CASE("store: data survives reopening; a newer schema is refused", "[store]") {
  const auto dir = std::filesystem::temp_directory_path() / ("paxsense-store-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "fleet.db").string();
  {
    Store st(path);
    st.create_car("c9", "Car 9", "metro-zhou2009");
  }
  {
    Store st(path);
    CHECK(st.car("c9"));
    db::Database d(path);
    d.exec("PRAGMA user_version=" + std::to_string(latest_schema_version() + 1));
  }
  CHECK_THROWS_WITH(Store(path), Catch::Contains("newer than this server"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("store: a car's latest summary and estimate, with cars interleaved", "[store]") {
  Store st(":memory:");
  st.create_car("c1", "Car 1", "metro-zhou2009");
  st.create_car("c2", "Car 2", "metro-zhou2009");
  auto d1 = st.create_device("c1").first, d2 = st.create_device("c2").first;
  CHECK_FALSE(st.latest_summary("c1"));
  CHECK_FALSE(st.latest_estimate("c1"));
  auto put = [&](const DeviceRow& d, std::uint64_t seq, std::int64_t now) {
    std::vector<PsdSummary> b{summary(d.device_id, d.car_id, seq)};
    EstimateRow e;
    e.car_id = d.car_id;
    e.device_id = d.device_id;
    e.seq = seq;
    e.passengers = static_cast<double>(seq);
    e.occupancy_status = "EMPTY";
    std::vector<EstimateRow> est{e};
    return st.insert_summaries(d.device_id, b, {encode_summary(b[0])}, now, nullptr, &est);
  };
  put(d1, 1, 1000);
  put(d2, 7, 1000);
  put(d1, 2, 1000);
  put(d2, 8, 1000);
  CHECK(st.latest_summary("c1")->summary.seq == 2);
  CHECK(st.latest_summary("c2")->summary.seq == 8);
  CHECK(st.latest_estimate("c1")->passengers == 2);
  CHECK(st.latest_estimate("c2")->passengers == 8);
  // A duplicate upload changes nothing.
  CHECK(put(d1, 1, 2000) == std::vector<IngestResult>{IngestResult::kDuplicate});
  CHECK(st.latest_summary("c1")->summary.seq == 2);
  CHECK(st.latest_estimate("c1")->passengers == 2);
  // Retention empties the table; the next summary (car c2) takes row ids the old ones had: car c1
  // has no latest summary, and its latest estimate (estimates are kept) is still its own.
  CHECK(st.delete_summaries_received_before(1500) == 4);
  // (Row ids 1, 2, 3: car c1's latest summary had id 3.)
  for (std::uint64_t seq : {9, 10, 11}) put(d2, seq, 3000);
  CHECK_FALSE(st.latest_summary("c1"));
  CHECK(st.latest_summary("c2")->summary.seq == 11);
  CHECK(st.latest_estimate("c1")->passengers == 2);
  CHECK(st.latest_estimate("c2")->passengers == 11);
}

TEST_CASE("store: migrations 8 to 14 from a version 7 database; car_latest and the row count filled", "[store]") {
  const auto dir = std::filesystem::temp_directory_path() / ("paxsense-store-v7-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "fleet.db").string();
  std::string dev1, dev2;
  {
    Store st(path);
    st.create_car("c1", "Car 1", "metro-zhou2009");
    st.create_car("c2", "Car 2", "metro-zhou2009");
    st.create_car("c3", "Car 3", "metro-zhou2009");
    dev1 = st.create_device("c1").first.device_id;
    dev2 = st.create_device("c2").first.device_id;
    for (std::uint64_t seq : {1, 2, 3}) {
      std::vector<PsdSummary> b{summary(dev1, "c1", seq)};
      st.insert_summaries(dev1, b, {encode_summary(b[0])}, 1000);
    }
    std::vector<PsdSummary> b{summary(dev2, "c2", 5)};
    st.insert_summaries(dev2, b, {encode_summary(b[0])}, 1000);
    EstimateRow e;
    e.car_id = "c1";
    e.device_id = dev1;
    e.seq = 2;
    e.passengers = 42;
    e.occupancy_status = "EMPTY";
    st.insert_estimate(e);
  }
  {
    // Back to version 7 as that schema left it: no car_latest or devices_car, the (car_id, id)
    // indexes, no device clock or previous-token columns, no keys' last use, no estimates' fit, no
    // index of interim summaries or count of rows.
    db::Database d(path);
    d.exec("DROP TABLE car_latest; DROP INDEX devices_car; CREATE INDEX summaries_car_latest ON summaries(car_id, id);"
           "CREATE INDEX estimates_car_latest ON estimates(car_id, id); ALTER TABLE devices DROP COLUMN clock_offset_ms;"
           "ALTER TABLE devices DROP COLUMN clock_synced; DROP INDEX devices_previous_token;"
           "ALTER TABLE devices DROP COLUMN previous_token_sha256; ALTER TABLE devices DROP COLUMN previous_token_until_ms;"
           "ALTER TABLE api_keys DROP COLUMN last_used_ms;"
           "ALTER TABLE estimates DROP COLUMN deviance_per_bin; ALTER TABLE estimates DROP COLUMN poor_fit;"
           "DROP INDEX summaries_interim; DROP INDEX estimates_interim; DROP TABLE row_counts; PRAGMA user_version=7");
  }
  Store st(path);
  CHECK(st.schema_version() == latest_schema_version());
  CHECK(st.latest_summary("c1")->summary.seq == 3);
  CHECK(st.latest_summary("c2")->summary.seq == 5);
  CHECK_FALSE(st.latest_summary("c3"));
  CHECK(st.latest_estimate("c1")->passengers == 42);
  // Version 13's fit: none recorded for an estimate made before it.
  CHECK_FALSE(st.latest_estimate("c1")->deviance_per_bin);
  CHECK_FALSE(st.latest_estimate("c1")->poor_fit);
  CHECK_FALSE(st.latest_estimate("c2"));
  CHECK(st.summary("c1", 2)->summary.seq == 2);
  // Version 14's count of rows.
  CHECK(st.summary_count() == 4);
  // Version 10's device clock: none reported yet, then what an upload said.
  CHECK_FALSE(st.devices_of_car("c1").at(0).clock_offset_ms);
  DeviceHealth h;
  h.clock_offset_ms = -12'000'000;
  h.clock_synced = false;
  st.touch_device(dev1, 2000, h);
  CHECK(st.devices_of_car("c1").at(0).clock_offset_ms == -12'000'000);
  CHECK(st.devices_of_car("c1").at(0).clock_synced == false);
  std::filesystem::remove_all(dir);
}

TEST_CASE("store: one summary and estimate by car and seq, across a replaced device", "[store]") {
  Store st(":memory:");
  st.create_car("c1", "Car 1", "metro-zhou2009");
  st.create_car("c2", "Car 2", "metro-zhou2009");
  auto put = [&](const DeviceRow& d, std::uint64_t seq, double passengers) {
    std::vector<PsdSummary> b{summary(d.device_id, d.car_id, seq)};
    EstimateRow e;
    e.car_id = d.car_id;
    e.device_id = d.device_id;
    e.seq = seq;
    e.passengers = passengers;
    e.occupancy_status = "EMPTY";
    std::vector<EstimateRow> est{e};
    st.insert_summaries(d.device_id, b, {encode_summary(b[0])}, 1000, nullptr, &est);
  };
  const DeviceRow old_dev = st.create_device("c1").first;
  put(old_dev, 1, 10);
  put(old_dev, 2, 20);
  const DeviceRow other = st.create_device("c2").first;
  put(other, 3, 30);
  // The replacement device starts its seqs again: seq 1 is now its summary, the newest.
  const DeviceRow new_dev = st.create_device("c1").first;
  put(new_dev, 1, 11);
  CHECK(st.summary("c1", 1)->summary.device_id == new_dev.device_id);
  CHECK(st.estimate("c1", 1)->passengers == 11);
  CHECK(st.summary("c1", 2)->summary.device_id == old_dev.device_id);
  CHECK(st.estimate("c1", 2)->device_id == old_dev.device_id);
  // Another car's seq is not this car's.
  CHECK_FALSE(st.summary("c1", 3));
  CHECK_FALSE(st.estimate("c1", 3));
  CHECK(st.estimate("c2", 3)->passengers == 30);
  CHECK_FALSE(st.estimate("nope", 1));
}

TEST_CASE("store: retention deletes in chunks up to the first row received at the cutoff", "[store]") {
  Store st(":memory:");
  st.create_car("c1", "Car 1", "metro-zhou2009");
  auto [dev, tok] = st.create_device("c1");
  std::uint64_t seq = 1;
  auto put = [&](int n, std::int64_t received) {
    std::vector<PsdSummary> b;
    std::vector<std::vector<std::uint8_t>> w;
    for (int k = 0; k < n; ++k) {
      b.push_back(summary(dev.device_id, "c1", seq++));
      w.push_back(encode_summary(b.back()));
    }
    st.insert_summaries(dev.device_id, b, w, received);
  };
  // More than two chunks of old rows, then newer ones.
  const int old_rows = static_cast<int>(2 * Store::kRetentionChunk + 123);
  for (int done = 0; done < old_rows; done += 500) put(std::min(500, old_rows - done), 1000 + done);
  put(10, 5000000);
  CHECK(st.delete_summaries_received_before(1000 + 600) == 1000);  // the first two uploads of 500
  CHECK(st.summary_count() == old_rows - 1000 + 10);
  CHECK(st.delete_summaries_received_before(2000000) == old_rows - 1000);
  CHECK(st.summary_count() == 10);
  CHECK(st.delete_summaries_received_before(2000000) == 0);
  CHECK(st.latest_summary("c1")->summary.seq == seq - 1);
  // Everything older than the cutoff: the table empties.
  CHECK(st.delete_summaries_received_before(9000000) == 10);
  CHECK(st.summary_count() == 0);
  CHECK(st.delete_summaries_received_before(9000000) == 0);
}

TEST_CASE("store: the writer checkpoints its WAL every interval, and the WAL stays bounded", "[store]") {
  testing::TempDb t("store-ckpt");
  {
    Store st(t.path.string());
    REQUIRE(st.wal_checkpoints());
    CHECK(st.wal_checkpoints()->checkpoints == 0);
    for (int c = 0; c < 8; ++c) st.create_car("c" + std::to_string(c), "Car", "metro-zhou2009");
    std::vector<std::string> devs;
    for (int c = 0; c < 8; ++c) devs.push_back(st.create_device("c" + std::to_string(c)).first.device_id);
    // Uploads of 10 summaries from 8 cars, each its own commit, until well past two intervals of
    // WalCheckpointerOptions::frames (4 000 frames) — bounded in count.
    std::uint64_t seq = 1;
    std::uintmax_t max_wal = 0;
    for (int u = 0; u < 3000 && st.wal_checkpoints()->checkpoints < 3; ++u) {
      const int c = u % 8;
      std::vector<PsdSummary> b;
      std::vector<std::vector<std::uint8_t>> w;
      for (int k = 0; k < 10; ++k, ++seq) {
        b.push_back(summary(devs[static_cast<std::size_t>(c)], "c" + std::to_string(c), seq));
        w.push_back(encode_summary(b.back()));
      }
      st.insert_summaries(devs[static_cast<std::size_t>(c)], b, w, 1000 + u);
      max_wal = std::max(max_wal, t.wal_bytes());
    }
    const auto ck = *st.wal_checkpoints();
    INFO("checkpoints " << ck.checkpoints << ", restarts " << ck.restarts << ", max WAL " << max_wal);
    CHECK(ck.checkpoints >= 3);
    CHECK(ck.restarts >= 1);
    CHECK(ck.failures == 0);
    CHECK(max_wal <= 3u * 4000u * (4096u + 24u));
    CHECK(st.summary_count() == static_cast<std::int64_t>(seq - 1));
  }
}

TEST_CASE("store: a size cap refuses writes as a full disk would, until retention frees room", "[store]") {
  testing::TempDb file("cap");
  Store st(file.path.string());
  st.create_car("c1", "Car 1", "metro-zhou2009");
  auto [dev, tok] = st.create_device("c1");
  const std::int64_t before = st.database_bytes();
  CHECK(before > 0);
  // The cap cannot go below the size in use; 0 removes it.
  CHECK(st.set_max_bytes(1) == before);
  const std::int64_t cap = st.set_max_bytes(before + 256 * 1024);
  CHECK(cap == before + 256 * 1024);
  std::uint64_t seq = 1;
  auto put = [&](std::int64_t received) {
    std::vector<PsdSummary> b;
    std::vector<std::vector<std::uint8_t>> w;
    for (int k = 0; k < 10; ++k) {
      b.push_back(summary(dev.device_id, "c1", seq + k));
      w.push_back(encode_summary(b.back()));
    }
    st.insert_summaries(dev.device_id, b, w, received);
    seq += 10;
  };
  bool full = false;
  int batches = 0;
  for (; batches < 2000 && !full; ++batches) {
    try {
      put(1000 + batches);
    } catch (const db::SqliteError& e) {
      full = e.is_full();
      INFO(e.what());
      REQUIRE(full);
    }
  }
  REQUIRE(full);
  CHECK(batches > 10);
  CHECK(st.database_bytes() <= cap);
  const std::int64_t stored = st.summary_count();
  CHECK(stored == 10 * (batches - 1));  // the refused batch left nothing behind (put() moves seq on only once stored)
  // Retention frees pages, which later writes use again within the cap.
  CHECK(st.delete_summaries_received_before(1000 + batches / 2) > 0);
  put(5000);
  CHECK(st.summary_count() < stored);
  CHECK(st.database_bytes() <= cap);
  // The cap removed: writes go on past it.
  CHECK(st.set_max_bytes(0) == 0);
  for (int k = 0; k < batches; ++k) put(6000 + k);
  CHECK(st.database_bytes() > cap);
}

TEST_CASE("store: a read scope's reads share one snapshot, until it ends", "[store]") {
  testing::TempDb t("store-scope");
  Store st(t.path.string());
  st.create_car("c1", "Car 1", "metro-zhou2009");
  {
    Store::ReadScope reads(st);
    CHECK_THROWS_AS(Store::ReadScope(st), std::logic_error);  // scopes do not nest
    REQUIRE(st.car("c1"));                                     // the snapshot begins here
    st.create_car("c2", "Car 2", "metro-zhou2009");            // committed through the writer
    CHECK_FALSE(st.car("c2"));                                 // not in the scope's snapshot
    CHECK(st.cars().size() == 1);
    // Another thread's reads are its own, and see the commit.
    bool seen_elsewhere = false;
    std::thread([&] { seen_elsewhere = st.car("c2").has_value(); }).join();
    CHECK(seen_elsewhere);
    reads.end();
    CHECK(st.car("c2"));  // each read its own transaction again
    reads.end();          // a second end does nothing
  }
  Store::ReadScope again(st);  // the ended scope is gone from this thread
  CHECK(st.cars().size() == 2);
}

TEST_CASE("store: a read scope on an in-memory store does nothing", "[store]") {
  Store st(":memory:");
  Store::ReadScope reads(st);
  st.create_car("c1", "Car 1", "metro-zhou2009");
  CHECK(st.car("c1"));  // the writer's own connection: it sees its writes
}
