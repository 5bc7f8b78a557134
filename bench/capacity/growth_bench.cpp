// Growth of the fleet database over a simulated month: D days of a C-car fleet with R rides per
// car per day, written through the server's Store (the same SQL and transactions as ingest:
// one transaction per upload batch, WAL, synchronous=FULL) into a file database. Each ride is
// what an agent sends: its interim summaries (the ride so far every --interim seconds) and its
// final summary, cut into uploads of B summaries, with the server's deletion of interim
// summaries whose ride's final summary is stored run S times a simulated day (the server runs it
// every minute; --sweeps-per-day 0 keeps them, as --keep-interim-summaries does). Per simulated
// day: store rate (summaries written per second, the day's deletions included), rows, file size,
// bytes on disk per row and per ride, and the latency of reading one car's day of estimate
// history (GET /api/v1/cars/{id}/estimates) and its latest summary, and of one final summary and
// its estimate by seq (GET /api/v1/cars/{id}/summaries/{seq}, /fit?seq=).
// The estimator is not run (its cost is measured by ingest_bench); estimates are stored as
// ingest stores them for an agent online, one row per summary (an agent online sends each
// summary as it is made; the uploads of B summaries here are for the store rate, one commit
// each). --interim-estimate-days N deletes the interim summaries' estimates older than N simulated
// days at the end of each day, as the server's retention does with --interim-estimate-days
// (0, the default: kept for the run, as with the default 90 days over a month).
//   growth_bench [--cars 1000] [--days 30] [--rides-per-day 100] [--batch 10] [--interim 20]
//                [--sweeps-per-day 10] [--interim-estimate-days 0] [--dir /tmp]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>

#include "bench/capacity/bench_server.hpp"
#include "common/db/sqlite.hpp"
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
  const char* kUsage =
      "usage: growth_bench [--cars C] [--days D] [--rides-per-day R] [--batch B] [--interim S (0: final summaries only)] "
      "[--sweeps-per-day N (0: keep interim summaries)] [--interim-estimate-days N (0: keep them)] [--dir DIR]";
  int cars = 1000, days = 30, rides = 100, batch = 10, sweeps = 10, interim_estimate_days = 0;
  double interim_s = 20;
  std::string base = std::filesystem::temp_directory_path().string();
  if (const int rc = bench::parse_flags(argc, argv, kUsage, [&](const std::string& n, const char* v) {
    if (n == "--cars") cars = std::atoi(v);
    else if (n == "--days") days = std::atoi(v);
    else if (n == "--rides-per-day") rides = std::atoi(v);
    else if (n == "--batch") batch = std::atoi(v);
    else if (n == "--interim") interim_s = std::atof(v);
    else if (n == "--sweeps-per-day") sweeps = std::atoi(v);
    else if (n == "--interim-estimate-days") interim_estimate_days = std::atoi(v);
    else if (n == "--dir") base = v;
    else return false;
    return true;
  }); rc >= 0)
    return rc;
  if (cars < 1 || days < 1 || rides < 1 || batch < 1 || batch > 500 || sweeps < 0 || sweeps > cars || !(interim_s == 0 || interim_s >= 5) ||
      interim_estimate_days < 0) {
    std::fprintf(stderr, "growth_bench: counts must be positive, batch 1-500, sweeps 0-cars, interim 0 or >= 5 s, interim-estimate-days >= 0\n");
    return 2;
  }
  const auto dir = std::filesystem::path(base) / ("paxsense-growth-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto db = dir / "fleet.db";
  // The pool's rides, each its summaries in the order sent (interims, then the final one).
  std::vector<std::vector<PsdSummary>> pool;
  for (PsdSummary& p : bench::simulated_stream(interim_s > 0 ? 160 : 40, 3, interim_s)) {
    if (pool.empty() || pool.back().back().ride_seq != p.ride_seq) pool.emplace_back();
    pool.back().push_back(std::move(p));
  }
  std::size_t pooled = 0;
  for (const auto& r : pool) pooled += r.size();
  const double per_ride = static_cast<double>(pooled) / static_cast<double>(pool.size());
  std::printf("growth: %d cars x %d days x %d rides/day, %.2f summaries a ride (%s), about %.0f summaries; upload batches of %d; "
              "interim summaries %s; interim estimates %s; %s\n",
              cars, days, rides, per_ride, interim_s > 0 ? "interim summaries every 20 s and the final one" : "final summaries only",
              static_cast<double>(cars) * days * rides * per_ride, batch,
              interim_s == 0 ? "none" : sweeps == 0 ? "kept" : ("deleted " + std::to_string(sweeps) + " times a day").c_str(),
              interim_estimate_days == 0 ? "kept" : ("deleted after " + std::to_string(interim_estimate_days) + " days").c_str(), db.c_str());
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
    const auto nc = static_cast<std::size_t>(cars);
    std::vector<std::uint64_t> seq(nc, 1), ride_no(nc, 0);
    std::vector<std::vector<std::uint64_t>> finals(nc);  // each car's final summaries' seqs
    std::vector<int> day_estimates(nc);
    std::printf("%4s %11s %10s %10s %9s %8s %8s %8s %12s %10s %9s %9s\n", "day", "summaries", "store/s", "deleted", "file MiB",
                "WAL MiB", "B/row", "B/ride", "day q p50", "p99 (ms)", "seq p50", "p99 (ms)");
    std::int64_t deleted_total = 0, estimates_deleted = 0;
    for (int d = 0; d < days; ++d) {
      const auto a = Clock::now();
      std::int64_t written = 0, deleted = 0;
      std::fill(day_estimates.begin(), day_estimates.end(), 0);
      for (int c = 0; c < cars; ++c) {
        const auto ci = static_cast<std::size_t>(c);
        const std::string car = "car-" + std::to_string(c);
        // The car's day as sent: every ride's summaries in order, retimed to its slot and renumbered.
        std::vector<PsdSummary> day;
        for (int r = 0; r < rides; ++r) {
          const auto& ride = pool[(ride_no[ci] + ci) % pool.size()];
          const std::int64_t start = t0 + d * 86400000LL + 5 * 3600000LL + static_cast<std::int64_t>(r) * (64800000LL / rides);
          for (const PsdSummary& p : ride) {
            PsdSummary s = p;
            s.device_id = dev[ci];
            s.car_id = car;
            s.seq = seq[ci]++;
            s.ride_seq = static_cast<std::uint32_t>(ride_no[ci]);
            s.ride_start_ms = start;
            s.ride_end_ms = start + (p.ride_end_ms - p.ride_start_ms);
            if (s.final) finals[ci].push_back(s.seq);
            day.push_back(std::move(s));
          }
          ++ride_no[ci];
        }
        for (std::size_t b0 = 0; b0 < day.size(); b0 += static_cast<std::size_t>(batch)) {
          const std::vector<PsdSummary> b(day.begin() + static_cast<std::ptrdiff_t>(b0),
                                          day.begin() + static_cast<std::ptrdiff_t>(std::min(day.size(), b0 + static_cast<std::size_t>(batch))));
          std::vector<std::vector<std::uint8_t>> wire;
          std::vector<server::EstimateRow> est;
          for (const PsdSummary& s : b) {
            wire.push_back(encode_summary(s));
            server::EstimateRow e;
            e.car_id = car;
            e.device_id = dev[ci];
            e.seq = s.seq;
            e.ride_seq = s.ride_seq;
            e.final = s.final;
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
          }
          day_estimates[ci] += static_cast<int>(est.size());
          store.insert_summaries(dev[ci], b, wire, b.back().ride_end_ms + 500, nullptr, &est);
        }
        written += static_cast<std::int64_t>(day.size());
        if (sweeps > 0 && (c + 1) % std::max(1, cars / sweeps) == 0) deleted += store.delete_superseded_interims();
      }
      if (sweeps > 0) deleted += store.delete_superseded_interims();
      deleted_total += deleted;
      if (interim_estimate_days > 0)  // retention at the day's end (the server: every 10 minutes)
        estimates_deleted += store.delete_interim_estimates_computed_before(t0 + (d + 1 - interim_estimate_days) * 86400000LL);
      const double secs = std::chrono::duration<double>(Clock::now() - a).count();
      // One car's day of history, for 200 random cars of this day.
      std::vector<double> q;
      for (int k = 0; k < 200; ++k) {
        const auto ci = static_cast<std::size_t>(rng() % static_cast<std::uint64_t>(cars));
        const std::string car = "car-" + std::to_string(ci);
        const std::int64_t from = t0 + d * 86400000LL;
        const auto b = Clock::now();
        const auto rows = store.estimates(car, from, from + 86400000LL, 10000);
        store.latest_summary(car);
        q.push_back(std::chrono::duration<double, std::milli>(Clock::now() - b).count());
        if (static_cast<int>(rows.size()) != day_estimates[ci])
          std::printf("  (car %s day %d: %zu rows, expected %d)\n", car.c_str(), d, rows.size(), day_estimates[ci]);
      }
      // One final summary and its estimate by (car, seq), any day so far (the /summaries/{seq} and
      // /fit?seq= lookups), for 200 random cars.
      std::vector<double> qs;
      for (int k = 0; k < 200; ++k) {
        const auto ci = static_cast<std::size_t>(rng() % static_cast<std::uint64_t>(cars));
        const std::uint64_t sq = finals[ci][rng() % finals[ci].size()];
        const auto b = Clock::now();
        const bool found = store.summary("car-" + std::to_string(ci), sq) && store.estimate("car-" + std::to_string(ci), sq);
        qs.push_back(std::chrono::duration<double, std::milli>(Clock::now() - b).count());
        if (!found) std::printf("  (car-%zu seq %ju not found)\n", ci, static_cast<std::uintmax_t>(sq));
      }
      const double total = static_cast<double>(store.summary_count());
      const double mib = file_mib(db), wal = file_mib(dir / "fleet.db-wal");
      const double rides_so_far = static_cast<double>(cars) * rides * (d + 1);
      std::printf("%4d %11.0f %10.0f %10lld %9.1f %8.1f %8.0f %8.0f %12.3f %10.3f %9.3f %9.3f\n", d + 1, total,
                  static_cast<double>(written) / secs, static_cast<long long>(deleted), mib, wal, (mib + wal) * 1048576.0 / total,
                  (mib + wal) * 1048576.0 / rides_so_far, bench::percentile(q, 50), bench::percentile(q, 99), bench::percentile(qs, 50),
                  bench::percentile(qs, 99));
      std::fflush(stdout);
    }
    std::printf("interim summaries deleted: %lld; interim summaries' estimates deleted: %lld\n", static_cast<long long>(deleted_total),
                static_cast<long long>(estimates_deleted));
  }
  // Where the bytes are: each table's and index's pages (SQLite's dbstat), after a checkpoint.
  {
    db::Database f(db.string());
    f.exec("PRAGMA wal_checkpoint(TRUNCATE)");
    db::Statement s(f, "SELECT name, SUM(pgsize), SUM(unused) FROM dbstat GROUP BY name ORDER BY SUM(pgsize) DESC LIMIT 8");
    std::printf("%-28s %10s %10s\n", "table or index", "MiB", "unused %");
    while (s.step())
      std::printf("%-28s %10.1f %10.1f\n", s.text(0).c_str(), static_cast<double>(s.int64(1)) / 1048576.0,
                  100.0 * static_cast<double>(s.int64(2)) / static_cast<double>(std::max<std::int64_t>(1, s.int64(1))));
    std::printf("%-28s %10.1f\n", "(free pages)",
                static_cast<double>(db::pragma_int(f, "freelist_count") * db::pragma_int(f, "page_size")) / 1048576.0);
  }
  std::filesystem::remove_all(dir);
  return 0;
}
