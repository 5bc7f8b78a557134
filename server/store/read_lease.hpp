#pragma once
// Store::ReadLease, for the store's own source files: a connection borrowed for reading, from
// the pool of read-only connections (at most 8 kept), or the writer itself, under the writer's
// lock, for ":memory:". Internal to server/store.

#include <memory>
#include <mutex>

#include "common/db/sqlite.hpp"
#include "server/store/store.hpp"

namespace paxsense::server {

class Store::ReadLease {
 public:
  ReadLease(Store& s) : s_(s) {
    if (s.path_ == ":memory:") {
      lock_ = std::unique_lock(s.write_mu_);
      db_ = s.writer_.get();
      return;
    }
    std::lock_guard l(s.pool_mu_);
    if (!s.pool_.empty()) {
      owned_ = std::move(s.pool_.back());
      s.pool_.pop_back();
    }
    if (!owned_) {
      db::OpenOptions o;
      o.read_only = true;
      owned_ = std::make_unique<db::Database>(s.path_, o);
    }
    db_ = owned_.get();
  }
  ~ReadLease() {
    if (owned_) {
      std::lock_guard l(s_.pool_mu_);
      if (s_.pool_.size() < 8) s_.pool_.push_back(std::move(owned_));
    }
  }
  db::Database& operator*() { return *db_; }

 private:
  Store& s_;
  std::unique_lock<std::mutex> lock_;
  std::unique_ptr<db::Database> owned_;
  db::Database* db_ = nullptr;
};

}  // namespace paxsense::server
