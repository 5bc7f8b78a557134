#pragma once
// The bounded outgoing queue of one feed client.
//
// Up to max_in_flight messages are handed to the connection at a time. Beyond that, messages
// are coalesced by key (the latest per car or train wins) and released as the connection drains,
// oldest key first, so a slow client sees fewer, newer updates and never more memory than one
// message per key. A client whose backlog has lasted longer than max_behind_s is behind(): the
// hub disconnects it. Not thread-safe: the owner holds a lock.

#include <cstddef>
#include <list>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace paxsense::server {

class Outbox {
 public:
  using Message = std::shared_ptr<const std::string>;
  Outbox(std::size_t max_in_flight, double max_behind_s) : max_in_flight_(max_in_flight), max_behind_s_(max_behind_s) {}

  // A message to deliver; returns it when it may be sent now, nullopt when it was queued.
  // An empty key marks a message worth nothing once late (a heartbeat): dropped when busy.
  std::optional<Message> offer(const std::string& key, Message m, double now_s);
  // The connection wrote one message; returns the next to send, if any.
  std::optional<Message> on_sent();

  bool behind(double now_s) const { return behind_since_ && now_s - *behind_since_ > max_behind_s_; }
  std::size_t in_flight() const { return in_flight_; }
  std::size_t backlog() const { return pending_.size(); }
  std::size_t coalesced() const { return coalesced_; }  // messages replaced by newer ones so far

 private:
  std::size_t max_in_flight_;
  double max_behind_s_;
  std::size_t in_flight_ = 0;
  std::size_t coalesced_ = 0;
  std::list<std::string> order_;  // keys waiting, oldest first
  std::map<std::string, std::pair<Message, std::list<std::string>::iterator>> pending_;
  std::optional<double> behind_since_;
};

}  // namespace paxsense::server
