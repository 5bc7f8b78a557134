#include "server/store/store.hpp"

#include <catch2/catch.hpp>
#include <filesystem>

#include "common/summary/codec.hpp"
#include "server/store/migrations.hpp"
#include "support/flat_summary.hpp"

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
