#include "server/metrics.hpp"

#include <charconv>
#include <sstream>

namespace paxsense::server {

// (A stream's default six significant digits would print "1.35056e+08" and lose a count's last
// digits.)
std::string format_sample(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string exposition(const char* name, const char* type, const char* help, double value) {
  return std::string("# HELP ") + name + " " + help + "\n# TYPE " + name + " " + type + "\n" + name + " " + format_sample(value) + "\n";
}

std::optional<double> sample_value(const std::string& text, const std::string& series) {
  const auto at = text.find("\n" + series + " ");
  if (at == std::string::npos) return std::nullopt;
  return std::stod(text.substr(at + series.size() + 2, text.find('\n', at + 1) - at - series.size() - 2));
}

Metrics::Metrics() : buckets_{0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5} {}

void Metrics::record_request(const std::string& route, const std::string& method, int status, double seconds) {
  std::lock_guard l(mu_);
  ++requests_[{route, method, status}];
  Hist& h = latency_[route];
  if (h.counts.empty()) h.counts.assign(buckets_.size(), 0);
  for (std::size_t i = 0; i < buckets_.size(); ++i)
    if (seconds <= buckets_[i]) ++h.counts[i];
  h.sum += seconds;
  ++h.n;
}

void Metrics::add_ingested(std::int64_t stored, std::int64_t duplicates, std::int64_t rejected) {
  std::lock_guard l(mu_);
  stored_ += stored;
  duplicates_ += duplicates;
  rejected_ += rejected;
}

namespace {
std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '\\' || c == '"') o.push_back('\\');
    if (c == '\n') {
      o += "\\n";
      continue;
    }
    o.push_back(c);
  }
  return o;
}

}  // namespace

void Metrics::record_estimate(double seconds, bool ok, bool poor_fit, bool hinted, bool load_hinted) {
  std::lock_guard l(mu_);
  (ok ? estimates_ok_ : estimates_failed_)++;
  if (poor_fit) ++estimates_poor_fit_;
  if (hinted) ++estimates_hinted_;
  if (load_hinted) ++estimates_load_hinted_;
  estimate_seconds_ += seconds;
}

void Metrics::add_superseded(std::int64_t n) {
  std::lock_guard l(mu_);
  estimates_superseded_ += n;
}

void Metrics::add_interims_deleted(std::int64_t n) {
  std::lock_guard l(mu_);
  interims_deleted_ += n;
}

void Metrics::record_db(double seconds) {
  std::lock_guard l(mu_);
  if (db_.counts.empty()) db_.counts.assign(buckets_.size(), 0);
  for (std::size_t i = 0; i < buckets_.size(); ++i)
    if (seconds <= buckets_[i]) ++db_.counts[i];
  db_.sum += seconds;
  ++db_.n;
}

std::string Metrics::render(const std::map<std::string, double>& gauges) const {
  std::lock_guard l(mu_);
  std::ostringstream o;
  o << "# HELP paxsense_http_requests_total HTTP requests by route, method and status.\n"
       "# TYPE paxsense_http_requests_total counter\n";
  for (const auto& [k, n] : requests_)
    o << "paxsense_http_requests_total{route=\"" << esc(std::get<0>(k)) << "\",method=\"" << esc(std::get<1>(k))
      << "\",status=\"" << std::get<2>(k) << "\"} " << n << "\n";
  o << "# HELP paxsense_http_request_duration_seconds Time from request header to response written.\n"
       "# TYPE paxsense_http_request_duration_seconds histogram\n";
  for (const auto& [route, h] : latency_) {
    for (std::size_t i = 0; i < buckets_.size(); ++i)
      o << "paxsense_http_request_duration_seconds_bucket{route=\"" << esc(route) << "\",le=\"" << buckets_[i] << "\"} "
        << h.counts[i] << "\n";
    o << "paxsense_http_request_duration_seconds_bucket{route=\"" << esc(route) << "\",le=\"+Inf\"} " << h.n << "\n";
    o << "paxsense_http_request_duration_seconds_sum{route=\"" << esc(route) << "\"} " << format_sample(h.sum) << "\n";
    o << "paxsense_http_request_duration_seconds_count{route=\"" << esc(route) << "\"} " << h.n << "\n";
  }
  o << "# HELP paxsense_summaries_ingested_total Summaries received, by outcome.\n"
       "# TYPE paxsense_summaries_ingested_total counter\n"
    << "paxsense_summaries_ingested_total{outcome=\"stored\"} " << stored_ << "\n"
    << "paxsense_summaries_ingested_total{outcome=\"duplicate\"} " << duplicates_ << "\n"
    << "paxsense_summaries_ingested_total{outcome=\"rejected\"} " << rejected_ << "\n";
  o << "# HELP paxsense_estimates_total Estimates computed on ingest, by outcome.\n# TYPE paxsense_estimates_total counter\n"
    << "paxsense_estimates_total{outcome=\"ok\"} " << estimates_ok_ << "\n"
    << "paxsense_estimates_total{outcome=\"failed\"} " << estimates_failed_ << "\n"
    << "# HELP paxsense_estimates_poor_fit_total Estimates (among the ok ones) whose spectrum the model explains poorly (poor_fit).\n"
       "# TYPE paxsense_estimates_poor_fit_total counter\n"
    << "paxsense_estimates_poor_fit_total " << estimates_poor_fit_ << "\n"
    << "# HELP paxsense_estimates_superseded_total Interim summaries stored without an estimate: a later summary of their ride came in "
       "the same upload.\n"
       "# TYPE paxsense_estimates_superseded_total counter\n"
    << "paxsense_estimates_superseded_total " << estimates_superseded_ << "\n"
    << "# HELP paxsense_estimates_hinted_total Estimates (among the ok ones) whose search started from the speed of an earlier "
       "estimate of the same ride.\n"
       "# TYPE paxsense_estimates_hinted_total counter\n"
    << "paxsense_estimates_hinted_total " << estimates_hinted_ << "\n"
    << "# HELP paxsense_estimates_load_hinted_total Estimates (among the ok ones) whose first speed scan was at the load of an earlier "
       "estimate: the same ride's (one of too few Welch averages to pin the speed), or the car's previous ride's final one.\n"
       "# TYPE paxsense_estimates_load_hinted_total counter\n"
    << "paxsense_estimates_load_hinted_total " << estimates_load_hinted_ << "\n"
    << "# HELP paxsense_interim_summaries_deleted_total Interim summaries deleted once their ride's final summary was stored "
       "(their estimates kept until retention; --keep-interim-summaries keeps them).\n"
       "# TYPE paxsense_interim_summaries_deleted_total counter\n"
    << "paxsense_interim_summaries_deleted_total " << interims_deleted_ << "\n"
    << "# HELP paxsense_estimator_seconds_total CPU time spent in the estimator.\n# TYPE paxsense_estimator_seconds_total counter\n"
    << "paxsense_estimator_seconds_total " << format_sample(estimate_seconds_) << "\n";
  o << "# HELP paxsense_db_ingest_seconds Time in the database for one ingest batch (transaction included).\n"
       "# TYPE paxsense_db_ingest_seconds histogram\n";
  for (std::size_t i = 0; i < buckets_.size(); ++i)
    o << "paxsense_db_ingest_seconds_bucket{le=\"" << buckets_[i] << "\"} " << (db_.counts.empty() ? 0 : db_.counts[i]) << "\n";
  o << "paxsense_db_ingest_seconds_bucket{le=\"+Inf\"} " << db_.n << "\npaxsense_db_ingest_seconds_sum " << format_sample(db_.sum)
    << "\npaxsense_db_ingest_seconds_count " << db_.n << "\n";
  for (const auto& [name, v] : gauges) o << "# TYPE " << name << " gauge\n" << name << " " << format_sample(v) << "\n";
  return o.str();
}

}  // namespace paxsense::server
