#include "common/util/time.hpp"

#include <catch2/catch.hpp>
#include <chrono>
#include <thread>

using namespace paxsense;

TEST_CASE("HTTP dates: IMF-fixdate both ways, whole seconds, malformed refused", "[util][time]") {
  CHECK(format_http_date(784111777000) == "Sun, 06 Nov 1994 08:49:37 GMT");
  CHECK(format_http_date(784111777999) == "Sun, 06 Nov 1994 08:49:37 GMT");
  CHECK(parse_http_date("Sun, 06 Nov 1994 08:49:37 GMT") == std::optional<std::int64_t>(784111777000));
  const std::int64_t t = 1796000123000;
  CHECK(parse_http_date(format_http_date(t)) == std::optional<std::int64_t>(t));
  CHECK_FALSE(parse_http_date("Sunday, 06-Nov-94 08:49:37 GMT"));
  CHECK_FALSE(parse_http_date("Sun, 06 Foo 1994 08:49:37 GMT"));
  CHECK_FALSE(parse_http_date("Sun, 06 Nov 1994 08:49:37 UTC"));
  CHECK_FALSE(parse_http_date(""));
}

TEST_CASE("a thread's CPU time grows with its work and not while it sleeps", "[util][time]") {
  // Work: spin until this thread has used 20 ms of CPU (bounded at 10 s of wall time).
  const double c0 = thread_cpu_s(), w0 = monotonic_s();
  volatile double sink = 0;
  while (thread_cpu_s() - c0 < 0.020 && monotonic_s() - w0 < 10)
    for (int i = 0; i < 10000; ++i) sink = sink + 1e-9 * i;
  CHECK(thread_cpu_s() - c0 >= 0.020);
  // Sleep: 200 ms of wall time, a few µs of CPU.
  const double c1 = thread_cpu_s();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(thread_cpu_s() - c1 < 0.050);
}
