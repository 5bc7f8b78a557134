#include "tools/cli.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>

#include "common/estimate/estimator.hpp"
#include "common/io/csv_log.hpp"

namespace paxsense::cli {

void add_service_accel_flag(Flags& f) {
  f.value("service-accel", "M/S2",
          "the fleet's traction and service braking rate; rides too short for a cruise spectrum are modelled over ramps at it", "1.0");
}

double service_accel(const Flags& f) {
  double a = 0;
  try {
    a = f.number("service-accel", 1.0);
  } catch (const std::exception& e) {
    throw UsageError(e.what());
  }
  if (const auto problem = estimate::service_accel_problem(a)) throw UsageError("--service-accel " + *problem);
  return a;
}

bool parse_or_help(Flags& f, int argc, char** argv) {
  f.toggle("help", "show this help");
  try {
    f.parse(argc, argv, 1);
  } catch (const FlagError& e) {
    throw UsageError(e.what());
  }
  if (f.has("help")) {
    std::cout << f.help_text();
    return false;
  }
  return true;
}

std::string input_path(const Flags& f) {
  if (f.positional().size() > 1) throw UsageError("expected at most one input file");
  return f.positional().empty() ? "-" : f.positional()[0];
}

std::vector<ImuSample> read_log(const std::string& path) {
  try {
    return read_csv_log_file(path);
  } catch (const CsvError& e) {
    throw UsageError(e.what());
  }
}

double estimate_fs(const std::vector<ImuSample>& s) {
  if (s.size() < 2) throw UsageError("log has fewer than 2 samples");
  std::vector<double> dt(s.size() - 1);
  for (std::size_t i = 1; i < s.size(); ++i) dt[i - 1] = s[i].time_s - s[i - 1].time_s;
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  const double fs = 1.0 / dt[dt.size() / 2];
  return std::round(fs * 1e6) / 1e6;
}

}  // namespace paxsense::cli
