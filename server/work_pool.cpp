#include "server/work_pool.hpp"

namespace paxsense::server {

namespace {
thread_local const WorkPool* t_pool = nullptr;  // the pool whose thread this is, if any
}

WorkPool::WorkPool(unsigned threads) {
  for (unsigned i = 0; i < (threads == 0 ? 1 : threads); ++i) threads_.emplace_back([this] { work(); });
}

WorkPool::~WorkPool() {
  {
    std::lock_guard l(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  for (auto& t : threads_) t.join();
}

bool WorkPool::on_own_thread() const { return t_pool == this; }

void WorkPool::submit(std::function<void()> job) {
  {
    std::lock_guard l(mu_);
    queue_.push_back(std::move(job));
  }
  cv_.notify_one();
}

void WorkPool::work() {
  t_pool = this;
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock l(mu_);
      cv_.wait(l, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and nothing left to run
      job = std::move(queue_.front());
      queue_.pop_front();
    }
    job();  // a packaged_task: it keeps its job's exception for the caller
  }
}

}  // namespace paxsense::server
