#pragma once
// A fixed set of threads for CPU-bound work that a request handler waits for. run(f) queues f,
// blocks until one of the pool's threads has run it, and returns its result (or rethrows its
// exception) in the caller. Called from one of this pool's own threads it runs f there at once,
// so work that queues work cannot deadlock the pool.
//
// Why: the server's I/O threads outnumber the cores (4 × cores: a handler waits for its
// commit's fsync), so with estimation run on them, as many estimates ran at once as uploads were
// in flight, and the store's serial writer, the TLS and HTTP work waited for a core behind them.
// Estimation on ingest runs here instead, on as many threads as cores (EstimationService).
// Jobs run in the order queued. The destructor stops and joins the threads: no run() may be in
// progress or begin once it has started.

#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace paxsense::server {

class WorkPool {
 public:
  explicit WorkPool(unsigned threads);  // at least one
  ~WorkPool();
  WorkPool(const WorkPool&) = delete;
  WorkPool& operator=(const WorkPool&) = delete;

  template <class F>
  std::invoke_result_t<F&> run(F&& f) {
    using R = std::invoke_result_t<F&>;
    if (on_own_thread()) return f();
    std::packaged_task<R()> task([&f]() -> R { return f(); });
    auto done = task.get_future();
    submit([&task] { task(); });  // (task outlives the job: this caller waits for it below)
    return done.get();
  }
  unsigned threads() const { return static_cast<unsigned>(threads_.size()); }

 private:
  bool on_own_thread() const;
  void submit(std::function<void()> job);
  void work();

  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> queue_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace paxsense::server
