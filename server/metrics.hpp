#pragma once
// Server metrics in the Prometheus text exposition format (version 0.0.4).
// Thread-safe; recording costs a mutex and a map lookup.

#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

namespace paxsense::server {

// A sample value in the exposition format: the shortest text that reads back as the same
// double ("135056384", "0.25").
std::string format_sample(double v);
// One metric without labels: its HELP and TYPE lines and its sample.
std::string exposition(const char* name, const char* type, const char* help, double value);
// The value of one series in an exposition text (what render() writes): `series` as it stands
// before the value, a name or a name with its labels; nullopt when the text has no such line.
std::optional<double> sample_value(const std::string& text, const std::string& series);

class Metrics {
 public:
  Metrics();
  void record_request(const std::string& route, const std::string& method, int status, double seconds);
  void add_ingested(std::int64_t stored, std::int64_t duplicates, std::int64_t rejected);
  // poor_fit: Estimate::poor_fit; hinted: searched from an earlier estimate's speed (SearchHint);
  // load_hinted: its first coarse scan at an earlier estimate's load (SearchHint without a speed)
  void record_estimate(double seconds, bool ok, bool poor_fit = false, bool hinted = false, bool load_hinted = false);
  // Interim summaries not estimated: a later summary of their ride came in the same upload.
  void add_superseded(std::int64_t n);
  // Interim summaries deleted once their ride's final summary was stored
  // (Store::delete_superseded_interims).
  void add_interims_deleted(std::int64_t n);
  void record_db(double seconds);  // time spent in ingest transactions
  // Text for GET /metrics; `gauges` adds name → value lines (e.g. database rows).
  std::string render(const std::map<std::string, double>& gauges) const;

 private:
  mutable std::mutex mu_;
  std::vector<double> buckets_;
  std::map<std::tuple<std::string, std::string, int>, std::int64_t> requests_;
  struct Hist {
    std::vector<std::int64_t> counts;
    double sum = 0;
    std::int64_t n = 0;
  };
  std::map<std::string, Hist> latency_;
  std::int64_t stored_ = 0, duplicates_ = 0, rejected_ = 0;
  std::int64_t estimates_ok_ = 0, estimates_failed_ = 0, estimates_poor_fit_ = 0, estimates_superseded_ = 0;
  std::int64_t estimates_hinted_ = 0, estimates_load_hinted_ = 0, interims_deleted_ = 0;
  double estimate_seconds_ = 0;
  Hist db_;
};

}  // namespace paxsense::server
