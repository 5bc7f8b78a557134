// The feed hub with fake connections: selection, snapshot, fan-out to subscribers only,
// coalescing for a connection that does not drain, and the slow-client disconnect.
#include "server/feed/feed_hub.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <thread>

#include "server/estimation.hpp"
#include "support/flat_summary.hpp"

using namespace paxsense;
using namespace paxsense::server;
using nlohmann::json;

namespace {
// A connection that records what it was given and acknowledges writes only when told.
struct FakePeer : WebSocketPeer {
  std::vector<std::string> sent;
  std::optional<std::uint16_t> closed;
  std::string remote = "127.0.0.9";
  void send(std::shared_ptr<const std::string> t) override { sent.push_back(*t); }
  void close(std::uint16_t code, const std::string&) override { closed = code; }
  const std::string& remote_address() const override { return remote; }
  json last() const { return json::parse(sent.back()); }
};

struct World {
  Store store{":memory:"};
  Metrics metrics;
  EstimationService estimation{store, metrics};
  ApiContext ctx{store, metrics, ApiOptions{}, estimation};
  std::string admin = store.create_api_key(Role::kAdmin, "test");
  std::map<std::string, std::string> device;
  World() {
    for (const char* c : {"c1", "c2", "c3", "c4"}) {
      store.create_car(c, std::string("Car ") + c, "metro-zhou2009");
      device[c] = store.create_device(c).first.device_id;
    }
    store.put_train("T1", {"c2", "c1"});
    store.put_train("T2", {"c3"});
    store.put_line("L1", "Red line", {"T2", "T1"});
  }
  void add_estimate(const std::string& car, std::uint64_t seq, double pax) {
    EstimateRow e;
    e.car_id = car;
    e.device_id = device.at(car);
    e.seq = seq;
    e.passengers = pax;
    e.passengers_low = pax - 5;
    e.passengers_high = pax + 5;
    e.occupancy_status = "MANY_SEATS_AVAILABLE";
    store.insert_estimate(e);
  }
};

struct Conn {
  std::shared_ptr<FakePeer> peer = std::make_shared<FakePeer>();
  WebSocketHandlers h;
};

Conn connect(FeedHub& hub, const std::string& key, std::map<std::string, std::string> query, int* status = nullptr) {
  Request req;
  req.method = "GET";
  req.path = "/api/v1/feed";
  req.query = std::move(query);
  if (!key.empty()) req.headers["authorization"] = "Bearer " + key;
  UpgradeDecision d = hub.upgrade(req);
  Conn c;
  if (status) *status = d.refuse ? d.refuse->status : 101;
  if (!d.refuse) c.h = d.accept(c.peer);
  return c;
}
}  // namespace

TEST_CASE("feed hub: keys, selections and refusals", "[feed]") {
  World w;
  FeedHub hub(w.ctx, FeedOptions{});
  int st = 0;
  connect(hub, "", {{"train", "T1"}}, &st);
  CHECK(st == 401);
  connect(hub, "pxk_nonsense_but_long", {{"train", "T1"}}, &st);
  CHECK(st == 401);
  connect(hub, w.store.create_device("c4").second, {{"train", "T1"}}, &st);
  CHECK(st == 403);
  connect(hub, w.admin, {{"train", "T9"}}, &st);
  CHECK(st == 404);
  connect(hub, w.admin, {{"train", "T1"}, {"line", "L1"}}, &st);
  CHECK(st == 400);
  connect(hub, w.admin, {{"line", "L1"}, {"next", "0"}}, &st);
  CHECK(st == 400);
  // The key may come in the query (browsers cannot set headers on a websocket).
  auto c = connect(hub, "", {{"train", "T1"}, {"key", w.admin}}, &st);
  CHECK(st == 101);
  CHECK(hub.stats().clients == 1);
  c.h.on_closed();
  CHECK(hub.stats().clients == 0);

  ApiOptions pub;
  pub.public_feed = true;
  ApiContext open_ctx{w.store, w.metrics, pub, w.estimation};
  FeedHub open_hub(open_ctx, FeedOptions{});
  connect(open_hub, "", {{"train", "T1"}}, &st);
  CHECK(st == 101);
  connect(open_hub, "pxk_nonsense_but_long", {{"train", "T1"}}, &st);
  CHECK(st == 401);  // a wrong key is still wrong
}

TEST_CASE("feed hub: snapshot in order of travel, then updates only for the selection", "[feed]") {
  World w;
  w.add_estimate("c1", 1, 42);
  FeedHub hub(w.ctx, FeedOptions{});
  auto t1 = connect(hub, w.admin, {{"train", "T1"}});
  auto line = connect(hub, w.admin, {{"line", "L1"}, {"next", "1"}});
  auto all = connect(hub, w.admin, {{"all", "1"}});
  REQUIRE(t1.peer->sent.size() == 1);
  json snap = t1.peer->last();
  CHECK(snap["type"] == "snapshot");
  CHECK(snap["version"] == 1);
  REQUIRE(snap["trains"].size() == 1);
  CHECK(snap["trains"][0]["line_id"] == "L1");
  REQUIRE(snap["trains"][0]["cars"].size() == 2);
  CHECK(snap["trains"][0]["cars"][0]["car_id"] == "c2");
  CHECK(snap["trains"][0]["cars"][1]["car_id"] == "c1");
  CHECK(snap["trains"][0]["cars"][1]["estimate"]["passengers"] == 42.0);
  CHECK(snap["trains"][0]["cars"][0]["estimate"].is_null());
  // next=1 of L1 is its first train, T2.
  CHECK(line.peer->last()["trains"][0]["train_id"] == "T2");
  CHECK(all.peer->last()["trains"].size() == 2);
  CHECK(all.peer->last()["cars_without_train"][0]["car_id"] == "c4");

  w.add_estimate("c1", 2, 77);
  hub.publish_car(*w.store.car("c1"));
  CHECK(t1.peer->sent.size() == 2);
  CHECK(t1.peer->last()["type"] == "car");
  CHECK(t1.peer->last()["car"]["estimate"]["passengers"] == 77.0);
  CHECK(line.peer->sent.size() == 1);  // T2 only
  CHECK(all.peer->sent.size() == 2);
  hub.publish_car(*w.store.car("c4"));  // in no train: only the whole-fleet client
  CHECK(t1.peer->sent.size() == 2);
  CHECK(all.peer->last()["car"]["car_id"] == "c4");

  // A consist change reaches the train's clients; a removed train says so.
  w.store.put_train("T1", {"c1", "c2"});
  hub.publish_train("T1");
  CHECK(t1.peer->last()["type"] == "train");
  CHECK(t1.peer->last()["train"]["cars"][0]["car_id"] == "c1");
  w.store.delete_train("T1");
  hub.publish_train("T1");
  CHECK(t1.peer->last()["type"] == "train_removed");

  // A subscribe message replaces the selection and sends a new snapshot; bad ones get errors.
  t1.h.on_message(R"({"type":"subscribe","trains":["T2"]})");
  CHECK(t1.peer->last()["type"] == "snapshot");
  CHECK(t1.peer->last()["trains"][0]["train_id"] == "T2");
  t1.h.on_message("not json");
  CHECK(t1.peer->last()["type"] == "error");
  t1.h.on_message(R"({"type":"subscribe","trains":["nope"]})");
  CHECK(t1.peer->last()["code"] == "unknown_train");
  for (auto* c : {&t1, &line, &all}) c->h.on_closed();
}

TEST_CASE("feed hub: a connection that does not drain gets coalesced updates, then is closed", "[feed]") {
  World w;
  FeedOptions o;
  o.max_in_flight = 2;
  o.max_behind_s = 0.3;
  o.heartbeat_s = 1000;
  FeedHub hub(w.ctx, o);
  auto slow = connect(hub, w.admin, {{"train", "T1"}});  // snapshot: 1 in flight, never acknowledged
  auto fast = connect(hub, w.admin, {{"train", "T1"}});
  for (int i = 0; i < 50; ++i) {
    w.add_estimate(i % 2 ? "c1" : "c2", static_cast<std::uint64_t>(i + 1), i);
    hub.publish_car(*w.store.car(i % 2 ? "c1" : "c2"));
    fast.h.on_sent(0);  // the fast client acknowledges everything
  }
  CHECK(fast.peer->sent.size() == 51);
  CHECK(slow.peer->sent.size() == 2);  // snapshot + one update; the rest waits, one per car
  CHECK(hub.stats().coalesced == 50 - 1 - 2);  // 50 updates: 1 sent, 2 waiting (one per car), the rest replaced
  CHECK_FALSE(slow.peer->closed);
  // It catches up on the newest value per car when it drains.
  slow.h.on_sent(0);
  slow.h.on_sent(0);
  REQUIRE(slow.peer->sent.size() == 4);
  std::set<double> latest{json::parse(slow.peer->sent[2])["car"]["estimate"]["passengers"].get<double>(),
                          json::parse(slow.peer->sent[3])["car"]["estimate"]["passengers"].get<double>()};
  CHECK(latest == std::set<double>{48.0, 49.0});
  // Behind again and for longer than the limit: disconnected with 1013; the fast one stays.
  for (int i = 0; i < 4; ++i) {
    w.add_estimate("c1", static_cast<std::uint64_t>(100 + i), i);
    hub.publish_car(*w.store.car("c1"));
    fast.h.on_sent(0);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  hub.tick();
  CHECK(slow.peer->closed == std::optional<std::uint16_t>(1013));
  CHECK_FALSE(fast.peer->closed);
  CHECK(hub.stats().slow_disconnects == 1);
}

TEST_CASE("feed hub: heartbeats, and a client that never subscribes is closed", "[feed]") {
  World w;
  FeedOptions o;
  o.heartbeat_s = 0.05;
  o.subscribe_timeout_s = 0.1;
  FeedHub hub(w.ctx, o);
  auto idle = connect(hub, w.admin, {});
  auto sub = connect(hub, w.admin, {{"train", "T2"}});
  CHECK(idle.peer->sent.empty());
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  hub.tick();
  CHECK(sub.peer->last()["type"] == "heartbeat");
  CHECK(idle.peer->closed == std::optional<std::uint16_t>(1008));
  CHECK_FALSE(sub.peer->closed);
}
