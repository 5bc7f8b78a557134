#include "server/feed/feed_hub.hpp"

#include <chrono>
#include <vector>

#include "common/util/log_line.hpp"
#include "server/feed/messages.hpp"

namespace paxsense::server {

using nlohmann::json;

namespace {
double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
Outbox::Message text(const json& j) { return std::make_shared<const std::string>(j.dump(-1, ' ', false, json::error_handler_t::replace)); }
}  // namespace

struct FeedHub::Client {
  Client(std::shared_ptr<WebSocketPeer> p, const FeedOptions& o) : peer(std::move(p)), outbox(o.max_in_flight, o.max_behind_s) {}
  std::shared_ptr<WebSocketPeer> peer;
  std::mutex mu;  // guards outbox and closing
  Outbox outbox;
  bool closing = false;
  double connected_s = now_s();
  // Guarded by the hub's mutex:
  Selection sel;
  bool subscribed = false;
};

FeedHub::FeedHub(ApiContext& ctx, FeedOptions o) : ctx_(ctx), opt_(o), last_heartbeat_s_(now_s()) {}
FeedHub::~FeedHub() = default;

UpgradeDecision FeedHub::upgrade(Request& req) {
  UpgradeDecision d;
  Request auth_req = req;
  if (auto k = req.query.find("key"); k != req.query.end() && !k->second.empty()) auth_req.headers["authorization"] = "Bearer " + k->second;
  if (auto deny = require_feed_reader(ctx_, auth_req)) return d.refuse = std::move(deny), d;
  Selection sel;
  SelectionError err;
  bool none = false;
  if (!selection_from_query(ctx_.store, req.query, &sel, &err, &none)) return d.refuse = error_response(err.status, err.code, err.message), d;
  {
    std::lock_guard l(mu_);
    if (clients_.size() >= opt_.max_clients) {
      d.refuse = error_response(503, "too_many_clients", "the feed is at its client limit; retry later");
      d.refuse->headers["Retry-After"] = "30";
      return d;
    }
  }
  d.accept = [this, sel = std::move(sel), none](std::shared_ptr<WebSocketPeer> peer) {
    auto c = std::make_shared<Client>(std::move(peer), opt_);
    {
      std::lock_guard l(mu_);
      clients_.emplace(c.get(), c);
    }
    connects_++;
    if (!none) subscribe(c, sel);
    WebSocketHandlers h;
    h.on_message = [this, c](const std::string& t) { on_message(c, t); };
    h.on_sent = [this, c](std::size_t) { on_sent(c); };
    h.on_closed = [this, c] { remove(c.get()); };
    return h;
  };
  return d;
}

void FeedHub::subscribe(const std::shared_ptr<Client>& c, Selection s) {
  // The client joins first and the snapshot is read after, so no change falls between them
  // (an update may arrive just before the snapshot; the snapshot already holds it).
  {
    std::lock_guard l(mu_);
    unindex(c.get());
    c->sel = s;
    c->subscribed = true;
    if (c->sel.all)
      by_train_["*"].insert(c.get());
    else
      for (const auto& t : c->sel.trains) by_train_[t].insert(c.get());
  }
  json snap = feed::snapshot(ctx_, s.describe, s.trains, s.all);
  snap["heartbeat_s"] = opt_.heartbeat_s;
  deliver(c, "snapshot", text(snap));
}

void FeedHub::on_message(const std::shared_ptr<Client>& c, const std::string& t) {
  json m;
  try {
    m = json::parse(t);
  } catch (const json::exception&) {
    return deliver(c, "error", text(feed::error("bad_json", "messages must be JSON objects")));
  }
  if (!m.is_object() || !m.contains("type") || !m["type"].is_string())
    return deliver(c, "error", text(feed::error("bad_message", "messages need a string 'type'")));
  if (m["type"] == "subscribe") {
    Selection s;
    SelectionError err;
    if (!selection_from_message(ctx_.store, m, &s, &err)) return deliver(c, "error", text(feed::error(err.code, err.message)));
    return subscribe(c, std::move(s));
  }
  deliver(c, "error", text(feed::error("bad_message", "unknown message type; clients send only 'subscribe'")));
}

void FeedHub::deliver(const std::shared_ptr<Client>& c, const std::string& key, const Outbox::Message& m) {
  std::optional<Outbox::Message> now;
  bool drop = false;
  {
    std::lock_guard l(c->mu);
    if (c->closing) return;
    const std::size_t before = c->outbox.coalesced();
    now = c->outbox.offer(key, m, now_s());
    coalesced_ += static_cast<std::int64_t>(c->outbox.coalesced() - before);
    drop = c->outbox.behind(now_s());
    if (drop) c->closing = true;
  }
  if (now) {
    messages_++;
    c->peer->send(*now);
  }
  if (drop) close_slow(c);
}

void FeedHub::on_sent(const std::shared_ptr<Client>& c) {
  std::optional<Outbox::Message> next;
  {
    std::lock_guard l(c->mu);
    next = c->outbox.on_sent();
  }
  if (next) {
    messages_++;
    c->peer->send(*next);
  }
}

void FeedHub::remove(Client* c) {
  std::shared_ptr<Client> keep;  // destroyed after the lock is released
  std::lock_guard l(mu_);
  auto it = clients_.find(c);
  if (it == clients_.end()) return;
  keep = it->second;
  unindex(c);
  clients_.erase(it);
}

void FeedHub::unindex(Client* c) {
  for (const auto& t : c->sel.all ? std::vector<std::string>{"*"} : c->sel.trains) {
    auto it = by_train_.find(t);
    if (it != by_train_.end() && (it->second.erase(c), it->second.empty())) by_train_.erase(it);
  }
}

void FeedHub::close_slow(const std::shared_ptr<Client>& c) {
  slow_++;
  LogLine() << "paxsense-server: feed client " << c->peer->remote_address() << " fell behind; disconnected";
  c->peer->close(1013, "too slow: fell behind the feed");
}

void FeedHub::fan_out(const std::string& train_key, const std::string& key, const std::function<Outbox::Message()>& message) {
  std::vector<std::shared_ptr<Client>> to;
  {
    std::lock_guard l(mu_);
    for (const std::string& k : {train_key, std::string("*")}) {
      if (k.empty()) continue;
      auto it = by_train_.find(k);
      if (it == by_train_.end()) continue;
      for (Client* c : it->second) to.push_back(clients_.at(c));
    }
  }
  if (to.empty()) return;  // nobody selects this train: the message is not even built
  const Outbox::Message m = message();
  for (const auto& c : to) deliver(c, key, m);
}

void FeedHub::publish_car(const CarRow& car) {
  fan_out(car.train_id.value_or(""), "car:" + car.car_id, [&] { return text(feed::car_update(ctx_, car)); });
}

void FeedHub::publish_train(const std::string& train_id) {
  auto t = ctx_.store.train(train_id);
  fan_out(train_id, "train:" + train_id, [&] { return text(t ? feed::train_update(ctx_, *t) : feed::train_removed(train_id)); });
}

void FeedHub::tick() {
  const double now = now_s();
  std::vector<std::shared_ptr<Client>> all, unsubscribed;
  const bool beat = now - last_heartbeat_s_ >= opt_.heartbeat_s;
  {
    std::lock_guard l(mu_);
    if (beat) last_heartbeat_s_ = now;
    for (const auto& [p, c] : clients_) {
      if (!c->subscribed && now - c->connected_s > opt_.subscribe_timeout_s) unsubscribed.push_back(c);
      all.push_back(c);
    }
  }
  for (const auto& c : unsubscribed) {
    std::lock_guard l(c->mu);
    if (c->closing) continue;
    c->closing = true;
    c->peer->close(1008, "no subscription within " + std::to_string(static_cast<int>(opt_.subscribe_timeout_s)) + " s");
  }
  const Outbox::Message hb = beat ? text(feed::heartbeat()) : nullptr;
  for (const auto& c : all) {
    if (beat) {
      deliver(c, "", hb);
      continue;
    }
    bool drop = false;
    {
      std::lock_guard l(c->mu);
      drop = !c->closing && c->outbox.behind(now);
      if (drop) c->closing = true;
    }
    if (drop) close_slow(c);
  }
}

FeedHub::Stats FeedHub::stats() const {
  Stats s;
  {
    std::lock_guard l(mu_);
    s.clients = clients_.size();
  }
  s.messages = messages_;
  s.coalesced = coalesced_;
  s.slow_disconnects = slow_;
  s.connects = connects_;
  return s;
}

}  // namespace paxsense::server
