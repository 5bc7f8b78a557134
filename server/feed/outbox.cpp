#include "server/feed/outbox.hpp"

namespace paxsense::server {

std::optional<Outbox::Message> Outbox::offer(const std::string& key, Message m, double now_s) {
  if (in_flight_ < max_in_flight_ && pending_.empty()) {
    ++in_flight_;
    return m;
  }
  if (key.empty()) return std::nullopt;
  auto it = pending_.find(key);
  if (it != pending_.end()) {
    it->second.first = std::move(m);
    ++coalesced_;
  } else {
    order_.push_back(key);
    pending_.emplace(key, std::make_pair(std::move(m), std::prev(order_.end())));
  }
  if (!behind_since_) behind_since_ = now_s;
  return std::nullopt;
}

std::optional<Outbox::Message> Outbox::on_sent() {
  if (in_flight_ > 0) --in_flight_;
  if (pending_.empty()) return std::nullopt;
  const std::string key = order_.front();
  order_.pop_front();
  auto it = pending_.find(key);
  Message m = std::move(it->second.first);
  pending_.erase(it);
  ++in_flight_;
  if (pending_.empty()) behind_since_.reset();  // caught up; a backlog that never empties stays behind
  return m;
}

}  // namespace paxsense::server
