// Growth of the fleet database over a simulated month: D days of a C-car fleet with R rides per
// car per day, written through the server's Store (the same SQL and transactions as ingest:
// one transaction per upload batch, WAL, synchronous=FULL) into a file database. Per simulated
// day: ingest rate, rows, file size, bytes per summary on disk, and the latency of reading one
// car's day of estimate history (GET /api/v1/cars/{id}/estimates) and its latest summary, and of
// one summary and its estimate by seq (GET /api/v1/cars/{id}/summaries/{seq}, /fit?seq=).
// The estimator is not run (its cost is measured by ingest_bench); estimates are stored as
// ingest would store them, one row per summary.
//   growth_bench [--cars 1000] [--days 30] [--rides-per-day 100] [--batch 10] [--dir /tmp]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>

#include "bench/capacity/bench_server.hpp"
#include "common/summary/codec.hpp"
#include "server/store/store.hpp"

using namespace paxsense;
using Clock = std::chrono::steady_clock;

namespace {
double file_mib(const std::filesystem::path& p) {
  std::error_code ec;
  const auto n = std::filesystem::file_size(p, ec);
  return ec ? 0.0 : static_cast<double>(n) / 1048576.0;
}
}  // namespace

int main(int argc, char** argv) {
  const char* kUsage = "usage: growth_bench [--cars C] [--days D] [--rides-per-day R] [--batch B] [--dir DIR]";
  int cars = 1000, days = 30, rides = 100, batch = 10;
  std::string base = std::filesystem::temp_directory_path().string();
  if (const int rc = bench::parse_flags(argc, argv, kUsage, [&](const std::string& n, const char* v) {
    if (n == "--cars") cars = std::atoi(v);
    else if (n == "--days") days = std::atoi(v);
    else if (n == "--rides-per-day") rides = std::atoi(v);
    else if (n == "--batch") batch = std::atoi(v);
    else if (n == "--dir") base = v;
    else return false;
    return true;
  }); rc >= 0)
    return rc;
  if (cars < 1 || days < 1 || rides < 1 || batch < 1 || batch > 500) {
    std::fprintf(stderr, "growth_bench: counts must be positive, batch 1-500\n");
    return 2;
  }
  const auto dir = std::filesystem::path(base) / ("paxsense-growth-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto db = dir / "fleet.db";
  const auto pool = bench::simulated_summaries(40, 3);
  std::printf("growth: %d cars x %d days x %d rides/day = %lld summaries (and as many estimates), upload batches of %d, %s\n", cars, days,
              rides, static_cast<long long>(cars) * days * rides, batch, db.c_str());
  {
    server::Store store(db.string());
    std::vector<std::string> dev(static_cast<std::size_t>(cars));
    for (int c = 0; c < cars; ++c) {
      const std::string id = "car-" + std::to_string(c);
      store.create_car(id, id, "metro-zhou2009");
      dev[static_cast<std::size_t>(c)] = store.create_device(id).first.device_id;
    }
    std::mt19937_64 rng(1);
    const std::int64_t t0 = 1796000000000;  // day 0, 00:00 UTC
    std::vector<std::uint64_t> seq(static_cast<std::size_t>(cars), 1);
    std::printf("%4s %12s %14s %10s %12s %12s %14s %14s %10s %10s\n", "day", "summaries", "ingest/s", "file MiB", "WAL MiB", "B/summary",
                "day query p50", "p99 (ms)", "seq p50", "p99 (ms)");
    for (int d = 0; d < days; ++d) {
      const auto a = Clock::now();
      for (int c = 0; c < cars; ++c) {
        const auto ci = static_cast<std::size_t>(c);
        const std::string car = "car-" + std::to_string(c);
        for (int r0 = 0; r0 < rides; r0 += batch) {
          std::vector<PsdSummary> b;
          std::vector<std::vector<std::uint8_t>> wire;
          std::vector<server::EstimateRow> est;
          for (int r = r0; r < std::min(rides, r0 + batch); ++r) {
            PsdSummary s = pool[(seq[ci] + ci) % pool.size()];
            s.device_id = dev[ci];
            s.car_id = car;
            s.seq = seq[ci]++;
            s.ride_seq = static_cast<std::uint32_t>(s.seq);
            s.ride_start_ms = t0 + d * 86400000LL + 5 * 3600000LL + static_cast<std::int64_t>(r) * (64800000LL / rides);
            s.ride_end_ms = s.ride_start_ms + 90000;
            wire.push_back(encode_summary(s));
            server::EstimateRow e;
            e.car_id = car;
            e.device_id = dev[ci];
            e.seq = s.seq;
            e.ride_seq = s.ride_seq;
            e.final = true;
            e.ride_start_ms = s.ride_start_ms;
            e.ride_end_ms = s.ride_end_ms;
            e.computed_ms = s.ride_end_ms + 100;
            e.passengers = static_cast<double>(rng() % 250);
            e.passengers_low = e.passengers - 5;
            e.passengers_high = e.passengers + 5;
            e.load_percent = e.passengers / 2.5;
            e.occupancy_status = "STANDING_ROOM_ONLY";
            e.speed_kmh = 60;
            e.n_avg = s.n_avg;
            est.push_back(e);
            b.push_back(std::move(s));
          }
          store.insert_summaries(dev[ci], b, wire, b.back().ride_end_ms + 500);
          store.insert_estimates(est);
        }
      }
      const double secs = std::chrono::duration<double>(Clock::now() - a).count();
      // One car's day of history, for 200 random cars of this day.
      std::vector<double> q;
      for (int k = 0; k < 200; ++k) {
        const std::string car = "car-" + std::to_string(rng() % static_cast<std::uint64_t>(cars));
        const std::int64_t from = t0 + d * 86400000LL;
        const auto b = Clock::now();
        const auto rows = store.estimates(car, from, from + 86400000LL, 10000);
        store.latest_summary(car);
        q.push_back(std::chrono::duration<double, std::milli>(Clock::now() - b).count());
        if (static_cast<int>(rows.size()) != rides) std::printf("  (car %s day %d: %zu rows, expected %d)\n", car.c_str(), d, rows.size(), rides);
      }
      // One summary and its estimate by (car, seq), any day so far (the /summaries/{seq} and
      // /fit?seq= lookups), for 200 random cars.
      std::vector<double> qs;
      for (int k = 0; k < 200; ++k) {
        const auto ci = static_cast<std::size_t>(rng() % static_cast<std::uint64_t>(cars));
        const std::uint64_t sq = 1 + rng() % (seq[ci] - 1);
        const auto b = Clock::now();
        const bool found = store.summary("car-" + std::to_string(ci), sq) && store.estimate("car-" + std::to_string(ci), sq);
        qs.push_back(std::chrono::duration<double, std::milli>(Clock::now() - b).count());
        if (!found) std::printf("  (car-%zu seq %ju not found)\n", ci, static_cast<std::uintmax_t>(sq));
      }
      const double n = static_cast<double>(cars) * rides;
      const double total = static_cast<double>(store.summary_count());
      const double mib = file_mib(db), wal = file_mib(dir / "fleet.db-wal");
      std::printf("%4d %12.0f %14.0f %10.1f %12.1f %12.0f %14.3f %14.3f %10.3f %10.3f\n", d + 1, total, n / secs, mib, wal,
                  (mib + wal) * 1048576.0 / total, bench::percentile(q, 50), bench::percentile(q, 99), bench::percentile(qs, 50),
                  bench::percentile(qs, 99));
      std::fflush(stdout);
    }
  }
  std::filesystem::remove_all(dir);
  return 0;
}
