// Store::delete_superseded_interims: an interim summary is deleted once its ride's final summary
// is stored; its estimate stays.
#include <catch2/catch.hpp>

#include "common/summary/codec.hpp"
#include "server/store/store.hpp"
#include "support/flat_summary.hpp"
#include "support/temp_db.hpp"

using namespace paxsense;
using namespace paxsense::server;

namespace {

// The estimate of the device's summary seq: passengers = seq.
EstimateRow estimate_of(const DeviceRow& d, std::uint64_t seq, std::uint32_t ride, bool final, std::int64_t computed_ms = 0) {
  EstimateRow e;
  e.car_id = d.car_id;
  e.device_id = d.device_id;
  e.seq = seq;
  e.ride_seq = ride;
  e.final = final;
  e.computed_ms = computed_ms;
  e.passengers = static_cast<double>(seq);
  e.occupancy_status = "EMPTY";
  return e;
}

// A ride's start, which its interim summaries and its final summary share; restarted_rides start
// again (an agent restarted during a ride numbers its next ride as the one cut short).
std::int64_t ride_start(std::uint32_t ride, bool restarted = false) { return 1796000000000 + ride * 1000000LL + (restarted ? 500000 : 0); }

// Summary seq of the device, of ride `ride` (a flat spectrum; the ride's summaries share its start).
PsdSummary summary_of(const DeviceRow& d, std::uint64_t seq, std::uint32_t ride, bool final, bool restarted = false) {
  PsdSummary s = testing::flat_summary(d.device_id, d.car_id, seq);
  s.ride_seq = ride;
  s.final = final;
  s.ride_start_ms = ride_start(ride, restarted);
  s.ride_end_ms = s.ride_start_ms + 60000;
  return s;
}

struct Car {
  Store& st;
  DeviceRow dev;
  using Row = std::tuple<std::uint64_t, std::uint32_t, bool>;  // {seq, ride_seq, final}
  // One upload of the device's summaries, each with an estimate unless told otherwise.
  std::vector<IngestResult> put(const std::vector<Row>& rows, bool with_estimates = true, bool restarted = false) {
    std::vector<PsdSummary> b;
    std::vector<std::vector<std::uint8_t>> wire;
    std::vector<EstimateRow> est;
    for (const auto& [seq, ride, final] : rows) {
      b.push_back(summary_of(dev, seq, ride, final, restarted));
      wire.push_back(encode_summary(b.back()));
      est.push_back(estimate_of(dev, seq, ride, final));
    }
    return st.insert_summaries(dev.device_id, b, wire, 1000, nullptr, with_estimates ? &est : nullptr);
  }
};

}  // namespace

TEST_CASE("store: an interim summary is deleted once its ride's final summary is stored; its estimate stays", "[store][interim]") {
  testing::TempDb tmp("interims");
  Store st(tmp.path.string());
  st.create_car("c1", "Car 1", "metro-zhou2009");
  st.create_car("c2", "Car 2", "metro-zhou2009");
  Car a{st, st.create_device("c1").first}, b{st, st.create_device("c2").first};
  // Car 1: ride 1 (two interims, then final), ride 2 (an interim; its final never came), ride 3
  // (final only), ride 4 (under way). Car 2, interleaved, shares the ride numbers: ride 1 under way.
  a.put({{1, 1, false}, {2, 1, false}});
  b.put({{1, 1, false}});
  a.put({{3, 1, true}, {4, 2, false}});
  a.put({{5, 3, true}, {6, 4, false}});
  REQUIRE(st.summary_count() == 7);

  CHECK(st.delete_superseded_interims() == 2);
  CHECK(st.summary_count() == 5);
  for (std::uint64_t seq : {1, 2}) {
    CHECK_FALSE(st.summary("c1", seq));
    REQUIRE(st.estimate("c1", seq));
    CHECK(st.estimate("c1", seq)->passengers == static_cast<double>(seq));
  }
  for (std::uint64_t seq : {3, 4, 5, 6}) CHECK(st.summary("c1", seq));
  CHECK(st.summary("c2", 1));
  // A retried upload of a deleted interim is still a duplicate, beside a new summary.
  CHECK(a.put({{2, 1, false}, {7, 4, false}}) == std::vector<IngestResult>{IngestResult::kDuplicate, IngestResult::kStored});
  CHECK_FALSE(st.summary("c1", 2));
  CHECK(st.estimate("c1", 2)->passengers == 2);
  CHECK(st.summary_count() == 6);
  // Nothing new to delete; then ride 4's final and car 2's ride 1 final.
  CHECK(st.delete_superseded_interims() == 0);
  a.put({{8, 4, true}});
  b.put({{2, 1, false}, {3, 1, true}});
  CHECK(st.delete_superseded_interims() == 4);
  for (std::uint64_t seq : {6, 7}) CHECK_FALSE(st.summary("c1", seq));
  for (std::uint64_t seq : {1, 2}) CHECK_FALSE(st.summary("c2", seq));
  CHECK(st.summary("c1", 4));  // ride 2's interim: its ride has no final summary
  CHECK(st.latest_summary("c1")->summary.seq == 8);
  CHECK(st.latest_summary("c2")->summary.seq == 3);
  CHECK(st.latest_estimate("c1")->passengers == 8);
  CHECK(st.summary_count() == 5);
  // Car 2's agent restarted during ride 2: the ride after the restart is numbered 2 as well, and
  // its final summary does not supersede the interims of the ride cut short.
  b.put({{4, 2, false}, {5, 2, false}});
  b.put({{6, 2, false}, {7, 2, true}}, false, true);
  CHECK(st.delete_superseded_interims() == 1);  // seq 6, of the ride after the restart
  for (std::uint64_t q : {4, 5, 7}) CHECK(st.summary("c2", q));
  CHECK_FALSE(st.summary("c2", 6));
  CHECK(st.summary_count() == 8);
  CHECK(st.delete_summaries_received_before(2000) == 8);
  CHECK(st.summary_count() == 0);
}
TEST_CASE("store: superseded interims are deleted in chunks; their pages hold new rows", "[store][interim]") {
  testing::TempDb tmp("interim-chunks");
  Store st(tmp.path.string());
  st.create_car("c1", "Car 1", "metro-zhou2009");
  Car a{st, st.create_device("c1").first};
  // 3 000 rides of four interims and a final: 12 000 interims, more than two chunks.
  const std::uint32_t rides = 3000;
  std::uint64_t seq = 1;
  for (std::uint32_t r = 0; r < rides; ++r, seq += 5)
    a.put({{seq, r, false}, {seq + 1, r, false}, {seq + 2, r, false}, {seq + 3, r, false}, {seq + 4, r, true}}, false);
  REQUIRE(4 * rides > 2 * Store::kInterimChunk);
  const auto before = st.database_bytes();
  CHECK(st.delete_superseded_interims() == 4 * rides);
  CHECK(st.delete_superseded_interims() == 0);
  CHECK(st.summary_count() == rides);
  for (std::uint64_t q : {1, 4, 5996, 14999}) CHECK_FALSE(st.summary("c1", q));
  for (std::uint64_t q : {5, 10, 15000}) CHECK(st.summary("c1", q));
  // The pages the interims held are free for new rows: the next 3 000 rides' final summaries
  // (without them, 1.2 times the room) need none.
  for (std::uint32_t r = rides; r < 2 * rides; ++r) a.put({{seq++, r, true}}, false);
  CHECK(st.database_bytes() == before);
}

TEST_CASE("store: retention deletes interim summaries' estimates past their age and keeps final ones", "[store][interim]") {
  testing::TempDb tmp("interim-estimates");
  Store st(tmp.path.string());
  st.create_car("c1", "Car 1", "metro-zhou2009");
  st.create_car("c2", "Car 2", "metro-zhou2009");
  const auto d1 = st.create_device("c1").first, d2 = st.create_device("c2").first;
  auto row = [](const DeviceRow& d, std::uint64_t seq, bool final, std::int64_t computed) { return estimate_of(d, seq, 0, final, computed); };
  // 6 000 interim estimates of car 1 (more than a chunk) and one final, computed at 1 000-6 999;
  // car 2's last estimate an interim one at 3 000; then car 1's newer ones.
  std::vector<EstimateRow> rows;
  for (std::uint64_t k = 0; k < 6000; ++k) rows.push_back(row(d1, k + 1, false, 1000 + static_cast<std::int64_t>(k)));
  rows.push_back(row(d1, 6001, true, 7000));
  st.insert_estimates(rows);
  st.insert_estimates({row(d2, 1, false, 3000)});
  st.insert_estimates({row(d1, 6002, false, 9000), row(d1, 6003, true, 9001)});
  REQUIRE(st.latest_estimate("c2"));

  CHECK(st.delete_interim_estimates_computed_before(1000) == 0);
  CHECK(st.delete_interim_estimates_computed_before(8000) == 6001);
  CHECK_FALSE(st.estimate("c1", 1));
  CHECK_FALSE(st.estimate("c1", 6000));
  CHECK(st.estimate("c1", 6001)->final);
  CHECK(st.estimate("c1", 6002));
  CHECK_FALSE(st.latest_estimate("c2"));  // its only estimate was past retention
  CHECK(st.latest_estimate("c1")->seq == 6003);
  CHECK(st.delete_interim_estimates_computed_before(8000) == 0);
  CHECK(st.estimates("c1", 0, 100000, 100).size() == 3);
}
