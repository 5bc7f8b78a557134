// The upload route's own cost, in process: POST /api/v1/summaries through the server's router
// (authentication, decoding, the lookups, estimation on the server's estimation pool, the group
// commit into a file database with WAL and synchronous=FULL, the answer), called from one thread
// with no network, TLS or HTTP parsing, so that the CPU it takes per upload can be counted
// exactly: under `valgrind --tool=callgrind --instr-atstart=no` the instructions of the measured
// uploads alone are counted (the estimator table's build before them is not), the same count on
// every run of the same binary, whatever the machine is doing. ingest_bench measures the whole
// server over HTTPS; this measures the part of it that the server's own code decides.
//   upload_path_bench [--uploads 2000] [--batch 10] [--cars 8] [--dir /tmp]
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define PAXSENSE_CALLGRIND_START() \
  do {                             \
    CALLGRIND_ZERO_STATS;          \
    CALLGRIND_START_INSTRUMENTATION; \
  } while (0)
#define PAXSENSE_CALLGRIND_STOP()     \
  do {                                \
    CALLGRIND_STOP_INSTRUMENTATION;   \
    CALLGRIND_DUMP_STATS_AT("upload_path_bench: measured uploads"); \
  } while (0)
#else
#define PAXSENSE_CALLGRIND_START() ((void)0)
#define PAXSENSE_CALLGRIND_STOP() ((void)0)
#endif

#include "bench/capacity/bench_server.hpp"
#include "common/summary/codec.hpp"
#include "server/api/api.hpp"

using namespace paxsense;
using namespace paxsense::server;
using Clock = std::chrono::steady_clock;

namespace {
double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Device {
  std::string id, token, car_id;
  std::vector<std::vector<std::uint8_t>> wires;  // the pool's summaries with this device's ids
  std::uint64_t next_seq = 1;
};

// One upload of `batch` summaries from device d: the pool's next ones, restamped with the next
// seqs and ride times one after another (as ingest_bench's clients send them).
Request upload(Device& d, const std::vector<PsdSummary>& pool, const bench::RideClock& clock, int batch) {
  Request req;
  req.method = "POST";
  req.target = req.path = "/api/v1/summaries";
  req.headers["authorization"] = "Bearer " + d.token;
  req.headers["content-type"] = kSummaryContentType;
  req.remote_address = "127.0.0.1";
  for (int b = 0; b < batch; ++b, ++d.next_seq) {
    const std::size_t k = d.next_seq % pool.size();
    std::vector<std::uint8_t>& w = d.wires[k];
    const std::int64_t start = clock.start(d.next_seq);
    restamp_summary(w, {d.next_seq, static_cast<std::uint32_t>(d.next_seq), start, start + (pool[k].ride_end_ms - pool[k].ride_start_ms)});
    req.body.append(reinterpret_cast<const char*>(w.data()), w.size());
  }
  return req;
}
}  // namespace

int main(int argc, char** argv) {
  const char* kUsage = "usage: upload_path_bench [--uploads U] [--batch B] [--cars C] [--dir DIR]";
  int uploads = 2000, batch = 10, cars = 8;
  std::string base = std::filesystem::temp_directory_path().string();
  if (const int rc = bench::parse_flags(argc, argv, kUsage, [&](const std::string& n, const char* v) {
        if (n == "--uploads") uploads = std::atoi(v);
        else if (n == "--batch") batch = std::atoi(v);
        else if (n == "--cars") cars = std::atoi(v);
        else if (n == "--dir") base = v;
        else return false;
        return true;
      });
      rc >= 0)
    return rc;
  if (uploads < 1 || batch < 1 || batch > 500 || cars < 1) {
    std::fprintf(stderr, "upload_path_bench: --uploads and --cars must be at least 1, --batch within 1-500\n");
    return 2;
  }
  const std::filesystem::path dir = std::filesystem::path(base) / ("paxsense-upload-path-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  int exit_code = 0;
  try {
    Store store((dir / "fleet.db").string());
    Metrics metrics;
    EstimationService estimation(store, metrics);
    ApiContext ctx{store, metrics, ApiOptions{}, estimation};
    Router router;
    add_all_routes(router, ctx);

    const auto pool = bench::simulated_summaries(40, 7);
    const bench::RideClock clock(pool);
    std::vector<Device> devices(static_cast<std::size_t>(cars));
    for (int c = 0; c < cars; ++c) {
      Device& d = devices[static_cast<std::size_t>(c)];
      d.car_id = "car-" + std::to_string(c + 1);
      store.create_car(d.car_id, "Car " + std::to_string(c + 1), "metro-zhou2009");
      auto [row, token] = store.create_device(d.car_id);
      d.id = row.device_id, d.token = token;
      for (PsdSummary s : pool) {
        s.device_id = d.id, s.car_id = d.car_id;
        d.wires.push_back(encode_summary(s));
      }
    }
    // Warm-up: every summary of the pool once per car, and at least three uploads per car (the
    // estimator table is built on the first upload, its whole-ride part on the first whole ride).
    auto post = [&](Device& d) {
      Request req = upload(d, pool, clock, batch);
      const Response r = router.dispatch(req);
      if (r.status != 200) throw std::runtime_error("upload answered " + std::to_string(r.status) + ": " + r.body);
    };
    const int warm_rounds = std::max(3, static_cast<int>((pool.size() + static_cast<std::size_t>(batch) - 1) / static_cast<std::size_t>(batch)));
    for (int round = 0; round < warm_rounds; ++round)
      for (Device& d : devices) post(d);

    const double cpu0 = cpu_seconds();
    const auto t0 = Clock::now();
    PAXSENSE_CALLGRIND_START();
    for (int u = 0; u < uploads; ++u) post(devices[static_cast<std::size_t>(u % cars)]);
    PAXSENSE_CALLGRIND_STOP();
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count(), cpu = cpu_seconds() - cpu0;
    const double n = uploads, s = static_cast<double>(uploads) * batch;
    std::printf("upload path in process: %d uploads of %d summaries over %d cars, one caller, file database (WAL, synchronous=FULL)\n", uploads,
                batch, cars);
    std::printf("  CPU %8.1f us per upload  %7.1f us per summary (process user + system)\n", 1e6 * cpu / n, 1e6 * cpu / s);
    std::printf("  wall %7.1f us per upload  %7.1f us per summary (one upload at a time: each waits for its own commit's fsync)\n",
                1e6 * wall / n, 1e6 * wall / s);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "upload_path_bench: %s\n", e.what());
    exit_code = 1;
  }
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  return exit_code;
}
