#pragma once
// Group commit: the writes of threads that arrive while a commit is in progress go into the next
// transaction together, so that one fsync serves them all (with synchronous=FULL an fsync per
// upload would bound ingest by the disk's sync rate, and hold the writer lock through it).
//
// run(work) returns once the transaction holding `work` has committed, exactly as if it had
// committed alone: a caller acknowledges its data only after run() returned. `work` runs on the
// thread that leads the group (the caller's own or another waiting caller's), with the writer
// lock held: if it throws, only its changes are rolled back and its exception is rethrown to its
// caller; if the commit fails, every caller of the group gets that error and nothing of the
// group is stored. At most max_group writes share a transaction.
// The group's writes run first one after another in the transaction, without savepoints. If one
// throws, the transaction is rolled back and every write of the group runs again, each under a
// savepoint of its own, the failing one's rolled back alone. So `work` may run twice, and must
// give the same result when run again after a rollback: it sets what it returns anew on each run
// and changes nothing outside the database. (A savepoint per write copied each page the write
// changed into an in-memory journal, about 20 % of SQLite's allocations on ingest.)

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <vector>

#include "common/db/sqlite.hpp"

namespace paxsense::server {

class CommitGroup {
 public:
  CommitGroup(db::Database& db, std::mutex& write_mu, std::size_t max_group = 64);
  void run(const std::function<void()>& work);
  // Transactions committed and writes they held, since construction (for tests and metrics).
  std::size_t commits() const;
  std::size_t writes() const;
  // Writes waiting for the next commit.
  std::size_t queued() const;

 private:
  // A waiting write. Each has its own condition variable: a leader wakes the writes it committed
  // and the next write to lead, not every waiting thread (with one shared condition variable,
  // each commit woke all of them, most to find their write still queued).
  struct Item {
    const std::function<void()>* work;
    std::exception_ptr error;
    bool done = false;
    std::condition_variable cv;
  };
  void commit(const std::vector<Item*>& group);
  bool commit_together(const std::vector<Item*>& group);  // false: one write threw, nothing stored
  void commit_apart(const std::vector<Item*>& group);

  db::Database& db_;
  std::mutex& write_mu_;
  const std::size_t max_group_;
  mutable std::mutex mu_;
  std::deque<Item*> queue_;
  bool leading_ = false;
  std::size_t commits_ = 0, writes_ = 0;
};

}  // namespace paxsense::server
