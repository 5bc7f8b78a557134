#pragma once
// Optional raw-sample recording (the report's SD-card logger), off by default: every sample the
// source delivers is appended to a CSV log in the project's format (common/io/csv_log) under
// dir, in files of at most max_file_bytes (raw-<UTC start>.csv, a new one when full), and the
// oldest files are deleted so the directory stays under max_total_bytes. A write error (disk
// full) stops the recording with one log line; sampling and summaries carry on.

#include <cstdint>
#include <fstream>
#include <functional>
#include <string>

#include "common/io/imu_sample.hpp"

namespace paxsense::agent {

struct RecorderOptions {
  std::string dir;  // empty: no recording
  std::uint64_t max_file_bytes = 50ull << 20;
  std::uint64_t max_total_bytes = 500ull << 20;
};

class RawRecorder {
 public:
  // utc_ms maps a sample's time to UTC (for file names). Creates dir; throws std::runtime_error.
  RawRecorder(const RecorderOptions& opt, std::function<std::int64_t(double)> utc_ms);
  ~RawRecorder();
  void write(const ImuSample& s);
  bool failed() const { return failed_; }
  std::uint64_t files_deleted() const { return deleted_; }

 private:
  void open_next(const ImuSample& first);
  void enforce_total();
  RecorderOptions opt_;
  std::function<std::int64_t(double)> utc_ms_;
  std::ofstream out_;
  std::string path_;
  std::uint64_t bytes_ = 0;
  std::uint64_t deleted_ = 0;
  bool failed_ = false;
  bool gyro_ = false, mag_ = false;
};

}  // namespace paxsense::agent
