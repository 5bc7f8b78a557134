#include "server/metrics.hpp"

#include <catch2/catch.hpp>

using namespace paxsense::server;

TEST_CASE("metrics print every digit of large gauges and sums", "[metrics]") {
  Metrics m;
  m.record_estimate(0.25, true);
  m.record_db(1234567.125);
  const std::string text = m.render({{"paxsense_estimator_table_bytes", 135056384.0},
                                      {"paxsense_tls_certificate_expiry_timestamp_seconds", 1868893097.0},
                                      {"paxsense_summaries_stored", 259200000.0}});
  // A stream's default six significant digits printed these as 1.35056e+08 and so on.
  CHECK(text.find("\npaxsense_estimator_table_bytes 135056384\n") != std::string::npos);
  CHECK(text.find("\npaxsense_tls_certificate_expiry_timestamp_seconds 1868893097\n") != std::string::npos);
  CHECK(text.find("\npaxsense_summaries_stored 259200000\n") != std::string::npos);
  CHECK(text.find("\npaxsense_estimator_seconds_total 0.25\n") != std::string::npos);
  CHECK(text.find("\npaxsense_db_ingest_seconds_sum 1234567.125\n") != std::string::npos);
  CHECK(text.find("e+") == std::string::npos);
}

TEST_CASE("a series' value is read back from the text render() writes", "[metrics]") {
  Metrics m;
  m.record_estimate(0.25, true);
  m.record_estimate(0.5, false);
  const std::string text = m.render({{"paxsense_estimator_table_bytes", 135056384.0}});
  CHECK(sample_value(text, "paxsense_estimator_table_bytes") == 135056384.0);
  CHECK(sample_value(text, "paxsense_estimates_total{outcome=\"ok\"}") == 1.0);
  CHECK(sample_value(text, "paxsense_estimates_total{outcome=\"failed\"}") == 1.0);
  CHECK(sample_value(text, "paxsense_estimator_seconds_total") == 0.75);
  CHECK_FALSE(sample_value(text, "paxsense_estimates_total"));  // (only with its labels)
  CHECK_FALSE(sample_value(text, "paxsense_no_such_metric"));
}
