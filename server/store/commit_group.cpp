#include "server/store/commit_group.hpp"

namespace paxsense::server {

CommitGroup::CommitGroup(db::Database& db, std::mutex& write_mu, std::size_t max_group)
    : db_(db), write_mu_(write_mu), max_group_(max_group == 0 ? 1 : max_group) {}

void CommitGroup::run(const std::function<void()>& work) {
  Item me{&work, nullptr, false, {}};
  std::unique_lock l(mu_);
  queue_.push_back(&me);
  while (!me.done) {
    if (leading_) {
      me.cv.wait(l);  // woken when this write is committed, or when it is first in line to lead
      continue;
    }
    // Lead: take what is queued (this caller's write among it, or it would be done), commit it.
    leading_ = true;
    std::vector<Item*> group;
    while (!queue_.empty() && group.size() < max_group_) {
      group.push_back(queue_.front());
      queue_.pop_front();
    }
    l.unlock();
    commit(group);
    l.lock();
    leading_ = false;
    ++commits_;
    writes_ += group.size();
    for (Item* it : group) {
      it->done = true;
      if (it != &me) it->cv.notify_one();
    }
    if (!queue_.empty()) queue_.front()->cv.notify_one();  // the next leader
  }
  if (me.error) std::rethrow_exception(me.error);
}

void CommitGroup::commit(const std::vector<Item*>& group) {
  try {
    std::lock_guard w(write_mu_);
    if (!commit_together(group)) commit_apart(group);
  } catch (...) {
    const std::exception_ptr e = std::current_exception();
    for (Item* it : group)
      if (!it->error) it->error = e;
  }
}

bool CommitGroup::commit_together(const std::vector<Item*>& group) {
  db::Transaction tx(db_);  // (rolled back by its destructor when not committed)
  for (Item* it : group) {
    try {
      (*it->work)();
    } catch (...) {
      if (group.size() > 1) return false;  // the others again, apart from it
      it->error = std::current_exception();  // alone: the rollback takes its changes, as a savepoint's would
      return true;
    }
  }
  tx.commit();
  return true;
}

void CommitGroup::commit_apart(const std::vector<Item*>& group) {
  db::Transaction tx(db_);
  for (Item* it : group) {
    db_.run("SAVEPOINT write");
    try {
      (*it->work)();
      db_.run("RELEASE write");
    } catch (...) {
      it->error = std::current_exception();
      db_.run("ROLLBACK TO write");  // a failure here fails the whole group (commit)
      db_.run("RELEASE write");
    }
  }
  tx.commit();
}

std::size_t CommitGroup::commits() const {
  std::lock_guard l(mu_);
  return commits_;
}

std::size_t CommitGroup::writes() const {
  std::lock_guard l(mu_);
  return writes_;
}

std::size_t CommitGroup::queued() const {
  std::lock_guard l(mu_);
  return queue_.size();
}

}  // namespace paxsense::server
