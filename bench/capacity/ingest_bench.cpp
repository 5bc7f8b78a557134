// Ingest capacity: N concurrent simulated agents, each its own HTTPS keep-alive connection and
// device token, posting batches of real summaries to paxsense-server as shipped (SQLite WAL with
// synchronous=FULL, estimation on ingest), after one untimed batch that builds the estimator's
// tables. Then the same clients against a bare Beast HTTPS
// endpoint (the project's HttpServer answering 200 with no work), and the ratio. Each client
// encodes its pool of summaries once and restamps each upload's seqs and ride times
// (restamp_summary), so that the load generator's own work takes little of the two cores; a
// device's rides follow one another in time, as a real car's do.
// --calibrated 1: each client's car gets a calibration of its own first (PUT, mass offsets
// spread over ±1.2 t and stiffness scales over 0.97–1.03), as a calibrated fleet's cars have.
// After the run: the server's estimator table cache (builds, evictions) and its estimates over the
// timed rounds (how many, how many hinted, the estimator's mean CPU time for one) from /metrics.
// --rounds R > 1: both endpoints stay up and the clients alternate between them, R rounds of
// seconds/R on each (shipped first in even rounds, bare first in odd ones), so that a spell of
// this virtual machine's speed falls on both alike; the ratio is then also printed per round.
// --server-threads T: the server's --threads (its I/O threads; by default 4 x the cores). Each
// upload holds one of them until its commit, so T bounds the uploads in flight.
// --interim S: the agents' interim period (SummarizerOptions::interim_every_s; the agent's default
// 20): each ride's summaries as an agent sends them, the ride so far every S seconds and then the
// final one; 0 sends final summaries only.
//   ingest_bench [--server build/server/paxsense-server] [--clients 8] [--batch 10] [--seconds 10] [--calibrated 0|1] [--rounds 1]
//                [--server-threads T] [--interim 20]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "bench/capacity/bench_server.hpp"
#include "common/net/tls.hpp"
#include "common/summary/codec.hpp"
#include "server/http/http_server.hpp"
#include "server/metrics.hpp"

using namespace paxsense;
using Clock = std::chrono::steady_clock;

namespace {
struct Result {
  double seconds = 0;
  std::int64_t uploads = 0, summaries = 0, errors = 0;
  std::vector<double> latency_ms;
  double per_second() const { return static_cast<double>(summaries) / seconds; }
  void add(const Result& r) {
    seconds += r.seconds, uploads += r.uploads, summaries += r.summaries, errors += r.errors;
    latency_ms.insert(latency_ms.end(), r.latency_ms.begin(), r.latency_ms.end());
  }
};

// Each client posts batches of `batch` summaries (its own device, increasing seq from
// (*next_seq)[c], which it leaves at the next unused one) until the deadline; bounded by time
// and by max_uploads per client.
Result run_clients(const net::HttpClientOptions& o, const std::vector<std::pair<std::string, std::string>>& devices,
                   const std::vector<std::string>& car_ids, const std::vector<PsdSummary>& pool, const bench::RideClock& clock, int batch,
                   double seconds, std::vector<std::uint64_t>* next_seq, int max_uploads = 1000000) {
  Result res;
  std::mutex mu;
  // Each client's summaries encoded once (its ids on every pool summary), then restamped with
  // each upload's seqs and times (restamp_summary): encoding quantises every bin (a log10 each), which took
  // about half of the clients' CPU (perf: log10, rounding, the checksum), on the cores they share
  // with the server.
  std::vector<std::vector<std::vector<std::uint8_t>>> wires(devices.size());
  for (std::size_t c = 0; c < devices.size(); ++c)
    for (PsdSummary s : pool) {
      s.device_id = devices[c].first;
      s.car_id = car_ids[c];
      wires[c].push_back(encode_summary(s));
    }
  const auto t0 = Clock::now();
  const auto deadline = t0 + std::chrono::duration<double>(seconds);
  std::vector<std::thread> threads;
  for (std::size_t c = 0; c < devices.size(); ++c) {
    threads.emplace_back([&, c] {
      net::HttpClient client(o);
      std::uint64_t seq = (*next_seq)[c];
      std::vector<double> lat;
      std::int64_t up = 0, sums = 0, err = 0;
      for (int n = 0; n < max_uploads && Clock::now() < deadline; ++n) {
        std::string body;
        for (int b = 0; b < batch; ++b) {
          const std::size_t k = (seq + c) % pool.size();
          std::vector<std::uint8_t>& w = wires[c][k];
          // The car's rides one after another, as a real car's are (the pool's own times repeat
          // every time through it, which put each car's rows at that many places of the time
          // indexes instead of their ends); a ride's interim summaries and its final one share
          // its ride_seq and start.
          const std::uint64_t ride = clock.ride(pool, seq + c);
          const std::int64_t start = clock.start(ride);
          restamp_summary(w, {seq, static_cast<std::uint32_t>(ride), start, start + (pool[k].ride_end_ms - pool[k].ride_start_ms)});
          ++seq;
          body.append(reinterpret_cast<const char*>(w.data()), w.size());
        }
        const auto a = Clock::now();
        try {
          auto r = client.request("POST", "/api/v1/summaries", body, kSummaryContentType, {{"Authorization", "Bearer " + devices[c].second}});
          if (r.status == 200) {
            ++up;
            sums += batch;
          } else {
            ++err;
          }
        } catch (const std::exception&) {
          ++err;
        }
        lat.push_back(std::chrono::duration<double, std::milli>(Clock::now() - a).count());
      }
      std::lock_guard l(mu);
      (*next_seq)[c] = seq;
      res.uploads += up;
      res.summaries += sums;
      res.errors += err;
      res.latency_ms.insert(res.latency_ms.end(), lat.begin(), lat.end());
    });
  }
  for (auto& t : threads) t.join();
  res.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return res;
}

void print(const char* what, const Result& r, double cpu_s) {
  std::printf("%-34s %7.1f uploads/s  %9.1f summaries/s  p50 %7.2f ms  p99 %7.2f ms  errors %lld  server CPU %.2f cores\n", what,
              static_cast<double>(r.uploads) / r.seconds, r.per_second(), bench::percentile(r.latency_ms, 50),
              bench::percentile(r.latency_ms, 99), static_cast<long long>(r.errors), cpu_s / r.seconds);
}
}  // namespace

int main(int argc, char** argv) {
  const char* kUsage = "usage: ingest_bench [--server BIN] [--clients N] [--batch B] [--seconds S] [--calibrated 0|1] [--rounds R] [--server-threads T] [--interim S]";
  bool calibrated = false;
  std::string bin = "build/server/paxsense-server";
  int clients = 8, batch = 10, rounds = 1, server_threads = 0;
  double seconds = 10, interim_s = 20;
  if (const int rc = bench::parse_flags(argc, argv, kUsage, [&](const std::string& n, const char* v) {
    if (n == "--server") bin = v;
    else if (n == "--clients") clients = std::atoi(v);
    else if (n == "--batch") batch = std::atoi(v);
    else if (n == "--seconds") seconds = std::atof(v);
    else if (n == "--calibrated") calibrated = std::atoi(v) != 0;
    else if (n == "--rounds") rounds = std::atoi(v);
    else if (n == "--server-threads") server_threads = std::atoi(v);
    else if (n == "--interim") interim_s = std::atof(v);
    else return false;
    return true;
  }); rc >= 0)
    return rc;
  if (clients < 1 || batch < 1 || !(seconds > 0) || rounds < 1 || server_threads < 0 || server_threads > 256 || !(interim_s == 0 || (interim_s >= 10 && interim_s <= 3600))) {
    std::fprintf(stderr, "%s\n--clients, --batch and --rounds must be at least 1, --seconds above 0, --server-threads 0-256, --interim 0 or 10-3600\n", kUsage);
    return 2;
  }
  // What agents send: with interim_s (the agent's default, 20 s) each ride's interim summaries and
  // then its final one; --interim 0, final summaries only (the figures before 2026-12-24, later still).
  const auto pool = interim_s > 0 ? bench::simulated_stream(160, 7, interim_s) : bench::simulated_summaries(40, 7);
  std::size_t interims = 0, interim_whole = 0;
  for (const auto& p : pool) interims += !p.final, interim_whole += !p.final && !p.cruise_only;
  const bench::RideClock clock(pool);
  const std::string threads_note = server_threads > 0 ? ", server --threads " + std::to_string(server_threads) : "";
  std::printf("ingest: %d clients%s, batches of %d real summaries (%zu distinct, %zu B each on the wire), %.0f s per endpoint%s, %u cores%s\n", clients,
              calibrated ? " (cars calibrated, one calibration each)" : "", batch, pool.size(), encode_summary(pool[0]).size(), seconds,
              rounds > 1 ? (" in " + std::to_string(rounds) + " alternating rounds").c_str() : "", std::thread::hardware_concurrency(),
              threads_note.c_str());
  std::printf("  the summaries: %zu of %zu interim (the ride so far every %.0f s, --interim), %zu of them of the whole ride so far; %llu rides\n",
              interims, pool.size(), interim_s, interim_whole, static_cast<unsigned long long>(clock.rides));

  // The bare endpoint: same TLS front end, a handler that does nothing.
  const auto dir = std::filesystem::temp_directory_path() / ("paxsense-bare-" + std::to_string(::getpid()));
  const auto pair = tls::ensure_self_signed(dir.string());
  server::HttpServerOptions ho;
  ho.port = 0;
  ho.cert_file = pair.cert_file;
  ho.key_file = pair.key_file;
  server::HttpServer bare(ho, [](server::Request&) { return server::Response{200, "application/json", "{}", {}}; },
                          [](const std::string&, const std::string&) { return std::size_t{8 * 1024 * 1024}; });
  std::thread bare_thread([&] { bare.run(); });  // idle while the clients load the shipped server
  net::HttpClientOptions bare_client;
  bare_client.base_url = "https://127.0.0.1:" + std::to_string(bare.port());
  bare_client.ca_file = pair.cert_file;
  std::vector<std::pair<std::string, std::string>> bare_devs;
  std::vector<std::string> bare_cars;
  for (int c = 0; c < clients; ++c) bare_devs.emplace_back("dev-" + std::to_string(c), "token"), bare_cars.push_back("car-" + std::to_string(c));
  std::vector<std::uint64_t> bare_seq(static_cast<std::size_t>(clients), 1);
  Result b;
  auto bare_round = [&](double s) { return run_clients(bare_client, bare_devs, bare_cars, pool, clock, batch, s, &bare_seq); };

  Result shipped;
  double shipped_cpu = 0;
  std::vector<double> round_ratios;
  {
    bench::BenchServer srv(bin, server_threads > 0 ? std::vector<std::string>{"--threads", std::to_string(server_threads)} : std::vector<std::string>{});
    std::vector<std::pair<std::string, std::string>> devs;
    std::vector<std::string> cars;
    for (int c = 0; c < clients; ++c) {
      cars.push_back("car-" + std::to_string(c));
      devs.push_back(srv.provision(cars.back()));
      if (calibrated) {
        const double u = clients > 1 ? static_cast<double>(c) / (clients - 1) : 0.5;
        const double offset = std::round(-1200 + 2400 * u), scale = 0.97 + 0.06 * std::fmod(0.618034 * c + 0.5, 1.0);
        char body[256];
        std::snprintf(body, sizeof body,
                      R"({"car_class":"metro-zhou2009","carbody_mass_offset_kg":%.0f,"bending_stiffness_scale":%.4f,"noise_ug_per_rthz":150,)"
                      R"("carbody_mass_offset_sd_kg":300,"bending_stiffness_log_sd":0.008,"mass_stiffness_correlation":0.99})",
                      offset, scale);
        srv.admin("PUT", "/api/v1/cars/" + cars.back() + "/calibration", body);
      }
    }
    // Warm-up, not timed: the whole pool from a car of its own, one summary an upload so that
    // every one is estimated, whole-ride spectra too: the estimator's table for the car class
    // (about 1 s to build, once per server) and its ramp part (about 2 s, on the first whole-ride
    // spectrum) are built before the clock starts. (One batch of 40 before: its estimated
    // summaries held no whole-ride spectrum, and the ramp part was built in the timed rounds.)
    const auto warm = srv.provision("car-warmup");
    std::vector<std::uint64_t> warm_seq(1, 1), seq(static_cast<std::size_t>(clients), 1);
    const int warm_uploads = static_cast<int>(pool.size());
    const Result w = run_clients(srv.client_options(), {warm}, {"car-warmup"}, pool, clock, 1, 120, &warm_seq, warm_uploads);
    if (w.uploads != warm_uploads) throw std::runtime_error("the warm-up uploads failed");
    // The estimates' counters from /metrics (their changes over the timed rounds are printed after
    // them: the warm-up's table build is not an estimate's cost).
    struct EstimateCounts {
      double ok = 0, hinted = 0, load_hinted = 0, superseded = 0, seconds = 0;
    };
    auto estimate_counts = [](const std::string& m) {
      auto value = [&](const std::string& name) { return server::sample_value(m, name).value_or(0.0); };
      return EstimateCounts{value("paxsense_estimates_total{outcome=\"ok\"}"), value("paxsense_estimates_hinted_total"),
                            value("paxsense_estimates_load_hinted_total"), value("paxsense_estimates_superseded_total"),
                            value("paxsense_estimator_seconds_total")};
    };
    const EstimateCounts before = estimate_counts(srv.admin("GET", "/metrics"));
    auto shipped_round = [&](double s) {
      const double cpu0 = srv.cpu_seconds();
      const Result r = run_clients(srv.client_options(), devs, cars, pool, clock, batch, s, &seq);
      shipped_cpu += srv.cpu_seconds() - cpu0;
      return r;
    };
    if (rounds == 1) {
      shipped = shipped_round(seconds);
    } else {
      for (int k = 0; k < rounds; ++k) {
        Result rs, rb;
        if (k % 2 == 0) {
          rs = shipped_round(seconds / rounds), rb = bare_round(seconds / rounds);
        } else {
          rb = bare_round(seconds / rounds), rs = shipped_round(seconds / rounds);
        }
        round_ratios.push_back(rs.per_second() / rb.per_second());
        shipped.add(rs), b.add(rb);
      }
    }
    print("paxsense-server (as shipped)", shipped, shipped_cpu);
    // The estimator's table cache over the whole run, warm-up included, and the estimates (/metrics).
    const std::string metrics = srv.admin("GET", "/metrics");
    auto metric = [&](const std::string& name) {
      const std::optional<double> v = server::sample_value(metrics, name);
      return v ? server::format_sample(*v) : std::string("?");
    };
    std::printf("  estimator tables: %s built, %s evicted, %s held (%.0f MB)\n", metric("paxsense_estimator_table_builds_total").c_str(),
                metric("paxsense_estimator_table_evictions_total").c_str(), metric("paxsense_estimator_tables").c_str(),
                server::sample_value(metrics, "paxsense_estimator_table_bytes").value_or(0.0) / 1e6);
    // Estimates over the timed rounds: how many, how many searched from their ride's earlier
    // estimate's speed or from its load alone (SearchHint), the summaries superseded in their
    // upload, and the estimator's CPU time per estimate.
    const EstimateCounts after = estimate_counts(metrics);
    const double made = after.ok - before.ok;
    std::printf("  estimates: %.0f (%.0f of them hinted, %.0f by a load alone), %.0f summaries superseded in their upload; %.1f us of the "
                "estimator's CPU each\n",
                made, after.hinted - before.hinted, after.load_hinted - before.load_hinted, after.superseded - before.superseded,
                made > 0 ? 1e6 * (after.seconds - before.seconds) / made : 0.0);
    std::printf("  database after the run: %.1f MiB in %s\n",
                static_cast<double>(std::filesystem::file_size(srv.dir() / "fleet.db")) / 1048576.0, "fleet.db (WAL not counted)");
  }

  if (rounds == 1) b = bare_round(seconds);
  print("bare Beast HTTPS endpoint", b, 0);
  bare.stop();
  bare_thread.join();
  std::filesystem::remove_all(dir);
  std::printf("ratio (shipped / bare, summaries per second): %.4f\n", shipped.per_second() / b.per_second());
  if (!round_ratios.empty()) {
    std::printf("  per round:");
    for (double r : round_ratios) std::printf(" %.4f", r);
    std::printf("\n");
  }
  return 0;
}
