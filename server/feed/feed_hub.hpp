#pragma once
// The live feed behind GET /api/v1/feed (websocket). Clients choose trains, a line or the whole
// fleet; on subscribing they get a snapshot, then a message whenever a car's estimate or a
// train's consist changes, and a heartbeat every heartbeat_s so a display can tell a quiet feed
// from a lost one. Each client has an Outbox: a slow client gets coalesced updates and is
// disconnected (1013) if it stays behind for max_behind_s; publishing never waits for a client.
//
// Who may connect is the API's feed rule (require_feed_reader: a viewer or admin key, or none
// in public signage mode).
// Thread-safety: every method may be called from any thread. publish_*() builds each message
// once and hands it to the subscribed clients' connections without blocking.

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>

#include "server/api/api.hpp"
#include "server/feed/outbox.hpp"
#include "server/feed/selection.hpp"
#include "server/http/http_server.hpp"

namespace paxsense::server {

struct FeedOptions {
  std::size_t max_in_flight = 16;   // messages handed to a connection before coalescing starts
  double max_behind_s = 15;         // a backlog older than this disconnects the client
  double heartbeat_s = 10;
  double subscribe_timeout_s = 10;  // a client that selected nothing must subscribe within this
  std::size_t max_clients = 20000;
};

class FeedHub {
 public:
  FeedHub(ApiContext& ctx, FeedOptions o);
  ~FeedHub();
  // Decides a websocket upgrade of GET /api/v1/feed: key (Authorization: Bearer, or ?key= for
  // browsers) and selection are checked before the handshake.
  UpgradeDecision upgrade(Request& req);
  // The car's latest estimate changed. `car` is its row as the caller read it (an upload's, read
  // as its request began; not read again here): its train is the one the update goes to.
  void publish_car(const CarRow& car);
  void publish_train(const std::string& train_id);  // consist changed, or the train was removed
  // Heartbeats, slow-client and subscribe-timeout checks; call about once a second.
  void tick();

  struct Stats {
    std::size_t clients = 0;
    std::int64_t messages = 0, coalesced = 0, slow_disconnects = 0, connects = 0;
  };
  Stats stats() const;

 private:
  struct Client;
  void subscribe(const std::shared_ptr<Client>& c, Selection s);
  void on_message(const std::shared_ptr<Client>& c, const std::string& text);
  void deliver(const std::shared_ptr<Client>& c, const std::string& key, const Outbox::Message& m);
  void on_sent(const std::shared_ptr<Client>& c);
  void remove(Client* c);
  void unindex(Client* c);  // takes c out of by_train_; mu_ held
  void close_slow(const std::shared_ptr<Client>& c);
  // Delivers message() to the clients that select train_key (or all trains); builds it only when
  // there is one.
  void fan_out(const std::string& train_key, const std::string& key, const std::function<Outbox::Message()>& message);

  ApiContext& ctx_;
  FeedOptions opt_;
  mutable std::mutex mu_;
  std::map<Client*, std::shared_ptr<Client>> clients_;
  std::map<std::string, std::set<Client*>> by_train_;  // "*": clients of the whole fleet
  double last_heartbeat_s_ = 0;
  std::atomic<std::int64_t> messages_{0}, coalesced_{0}, slow_{0}, connects_{0};
};

}  // namespace paxsense::server
