#include "server/work_pool.hpp"

#include <catch2/catch.hpp>
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

using namespace paxsense::server;

TEST_CASE("work pool: run returns the job's result, computed on a pool thread", "[pool]") {
  WorkPool pool(2);
  CHECK(pool.threads() == 2);
  const auto caller = std::this_thread::get_id();
  const auto ran_on = pool.run([] { return std::this_thread::get_id(); });
  CHECK(ran_on != caller);
  CHECK(pool.run([] { return std::string("estimate"); }) == "estimate");
  int side = 0;
  pool.run([&] { side = 7; });  // a void job
  CHECK(side == 7);
  CHECK(WorkPool(0).threads() == 1);
}

TEST_CASE("work pool: a job's exception reaches its caller, and the pool goes on", "[pool]") {
  WorkPool pool(1);
  CHECK_THROWS_WITH(pool.run([]() -> int { throw std::runtime_error("no estimate"); }), "no estimate");
  CHECK(pool.run([] { return 41 + 1; }) == 42);
}

TEST_CASE("work pool: at most its threads' count of jobs run at once, whatever the callers", "[pool]") {
  WorkPool pool(2);
  std::atomic<int> running{0}, most{0}, done{0};
  std::vector<std::thread> callers;
  for (int c = 0; c < 8; ++c)
    callers.emplace_back([&] {
      for (int k = 0; k < 5; ++k)
        pool.run([&] {
          const int now = ++running;
          for (int m = most.load(); now > m && !most.compare_exchange_weak(m, now);) {
          }
          std::this_thread::sleep_for(std::chrono::milliseconds(2));
          --running;
          ++done;
        });
    });
  for (auto& t : callers) t.join();
  CHECK(done == 40);
  CHECK(most <= 2);
  CHECK(most >= 1);
}

TEST_CASE("work pool: a job that runs work on its own pool runs it in place", "[pool]") {
  WorkPool pool(1);  // one thread: queuing the inner job behind the outer one would wait forever
  const int v = pool.run([&] {
    const auto outer = std::this_thread::get_id();
    return pool.run([&] { return std::this_thread::get_id() == outer ? 1 : 0; });
  });
  CHECK(v == 1);
  WorkPool other(1);  // another pool's job from a pool thread is queued there as from any caller
  CHECK(pool.run([&] { return other.run([] { return std::this_thread::get_id(); }) != std::this_thread::get_id(); }));
}
