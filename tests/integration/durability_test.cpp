// Durability: kill -9 during ingest loses no acknowledged summary; a restart keeps everything; a
// database that cannot grow refuses uploads (503) and keeps nothing of them.
#include <atomic>
#include <csignal>
#include <mutex>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "common/summary/codec.hpp"
#include "integration/server_fixture.hpp"
#include "support/flat_summary.hpp"
#include "test_paths.hpp"

using namespace paxsense;
using namespace paxsense::testing;
using nlohmann::json;

namespace {
std::string batch(const std::string& dev, const std::string& car, std::uint64_t first, int n) {
  std::string out;
  for (int i = 0; i < n; ++i) out += testing::flat_summary_wire(dev, car, first + static_cast<std::uint64_t>(i));
  return out;
}
}  // namespace

TEST_CASE("kill -9 during ingest loses no acknowledged summary", "[integration][durability]") {
  ServerFixture srv("kill9");
  auto [dev, token] = srv.provision("car-k");
  std::set<std::uint64_t> acked;
  std::mutex mu;  // guards acked
  std::atomic<bool> stop{false};
  std::thread uploader([&, dev = dev, token = token] {
    auto c = srv.client();
    std::uint64_t seq = 1;
    for (int b = 0; b < 400 && !stop; ++b) {  // bounded: at most 400 batches of 5
      try {
        const auto r = c->request("POST", "/api/v1/summaries", batch(dev, "car-k", seq, 5), kSummaryContentType,
                                  {{"Authorization", "Bearer " + token}});
        if (r.status == 200) {
          const json results = json::parse(r.body)["results"];
          std::lock_guard l(mu);
          for (const auto& x : results) acked.insert(x["seq"].get<std::uint64_t>());
        }
      } catch (const net::HttpError&) {
        break;  // the server is gone
      }
      seq += 5;
    }
  });
  // Let some batches through, then kill the server without warning. (The first batch waits for
  // the car's estimator table to be built, about a second, longer on a loaded machine.)
  auto count = [&] {
    std::lock_guard l(mu);
    return acked.size();
  };
  for (int i = 0; i < 3000 && count() < 50; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  srv.process().signal(SIGKILL);
  stop = true;
  uploader.join();
  REQUIRE(srv.process().wait(10));
  REQUIRE(acked.size() >= 5);

  // Restart on the same database and certificate: every acknowledged summary is there. (One read
  // per summary, more than the admin key's burst of 100 when the uploader got that far: the
  // restarted server does not limit the key's rate.)
  ServerFixture again("kill9-restart", {"--rate-limit-per-token", "0"}, srv.dir());
  auto c = again.client();
  const std::map<std::string, std::string> admin{{"Authorization", "Bearer " + again.admin_key()}};
  std::size_t found = 0;
  for (auto seq : acked) found += c->get("/api/v1/cars/car-k/summaries/" + std::to_string(seq), admin).status == 200;
  CHECK(found == acked.size());
  // The car, its device and the admin key survived too.
  CHECK(c->get("/api/v1/cars/car-k", admin).status == 200);
}

TEST_CASE("a database that cannot grow refuses uploads with 503, and takes them once it can", "[integration][durability]") {
  // --max-db-mb 1 stands for a full disk (SQLite answers both with SQLITE_FULL).
  ServerFixture srv("full", {"--max-db-mb", "1", "--rate-limit-per-token", "0"});
  auto [dev, token] = srv.provision("car-f");
  const std::map<std::string, std::string> device{{"Authorization", "Bearer " + token}};
  const std::map<std::string, std::string> admin{{"Authorization", "Bearer " + srv.admin_key()}};
  auto c = srv.client();
  std::uint64_t seq = 1;
  net::HttpResponse r;
  for (int b = 0; b < 400; ++b, seq += 10) {  // ~750 B a summary: about 130 batches fit
    r = c->request("POST", "/api/v1/summaries", batch(dev, "car-f", seq, 10), kSummaryContentType, device);
    if (r.status != 200) break;
  }
  INFO(r.body);
  REQUIRE(r.status == 503);
  CHECK(json::parse(r.body)["error"]["code"] == "storage_full");
  CHECK(r.header("retry-after") == "60");
  const std::uint64_t refused = seq;
  CHECK(refused > 100);
  r = c->request("POST", "/api/v1/summaries", batch(dev, "car-f", refused, 10), kSummaryContentType, device);
  CHECK(r.status == 503);
  // Reads go on; /metrics says why writes do not.
  CHECK(c->get("/api/v1/cars/car-f", admin).status == 200);
  CHECK(c->get("/readyz").status == 200);
  const std::string m = c->get("/metrics").body;
  CHECK(metric_value(m, "paxsense_storage_full_total") >= 2);
  CHECK(metric_value(m, "paxsense_database_max_bytes") == 1048576);
  CHECK(metric_value(m, "paxsense_database_bytes") <= 1048576);
  CHECK(metric_value(m, "paxsense_summaries_stored") == static_cast<double>(refused - 1));
  // One log line for the condition, not one per request; the cap at start.
  const std::string log = srv.process().log();
  CHECK(log.find("database capped at 1 MiB") != std::string::npos);
  const auto first = log.find("storage full: writes are refused with 503");
  REQUIRE(first != std::string::npos);
  CHECK(log.find("storage full", first + 1) == std::string::npos);
  CHECK(log.find("failed: database or disk is full") == std::string::npos);  // not logged as a 500

  // With room again (here: restarted without the cap), the agent's retry of the refused batch
  // is stored whole: nothing of it had been kept.
  srv.process().signal(SIGTERM);
  REQUIRE(srv.process().wait(20));
  ServerFixture again("full-restart", {}, srv.dir());
  auto c2 = again.client();
  r = c2->request("POST", "/api/v1/summaries", batch(dev, "car-f", refused, 10), kSummaryContentType, device);
  INFO(r.body);
  REQUIRE(r.status == 200);
  CHECK(json::parse(r.body)["stored"] == 10);
  CHECK(json::parse(r.body)["duplicates"] == 0);
}
