#pragma once
// Store::ReadLease, for the store's own source files: a connection borrowed for reading, from
// the pool of read-only connections (at most 8 kept), or the thread's open ReadScope's, or the
// writer itself, under the writer's lock, for ":memory:". Internal to server/store.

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
    if (Store::scope_ && &Store::scope_->s_ == &s) {
      db_ = Store::scope_->db_.get();
      return;
    }
    owned_ = s.take_reader();
    db_ = owned_.get();
  }
  ~ReadLease() {
    if (owned_) s_.give_back_reader(std::move(owned_));
  }
  db::Database& operator*() { return *db_; }

 private:
  Store& s_;
  std::unique_lock<std::mutex> lock_;
  std::unique_ptr<db::Database> owned_;
  db::Database* db_ = nullptr;
};

}  // namespace paxsense::server
