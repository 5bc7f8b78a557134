#include "agent/raw_recorder.hpp"

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "common/io/csv_log.hpp"
#include "common/util/log_line.hpp"
#include "common/util/time.hpp"

namespace paxsense::agent {

namespace fs = std::filesystem;

RawRecorder::RawRecorder(const RecorderOptions& opt, std::function<std::int64_t(double)> utc_ms) : opt_(opt), utc_ms_(std::move(utc_ms)) {
  std::error_code ec;
  fs::create_directories(opt_.dir, ec);
  if (ec) throw std::runtime_error("raw recording: cannot create '" + opt_.dir + "': " + ec.message());
}

RawRecorder::~RawRecorder() {
  if (out_.is_open()) out_.flush();
}

void RawRecorder::open_next(const ImuSample& first) {
  if (out_.is_open()) out_.close();
  std::string stamp = format_iso8601_ms(utc_ms_(first.time_s));  // 2026-12-13T05:04:00.290Z
  std::erase_if(stamp, [](char c) { return c == '-' || c == ':'; });
  path_ = (fs::path(opt_.dir) / ("raw-" + stamp + ".csv")).string();
  out_.open(path_, std::ios::out | std::ios::app);
  gyro_ = first.has_gyro;
  mag_ = first.has_mag;
  if (out_) write_csv_header(out_, gyro_, mag_);
  bytes_ = 0;
  enforce_total();
}

void RawRecorder::enforce_total() {
  std::vector<std::pair<std::string, std::uint64_t>> files;
  std::uint64_t total = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(opt_.dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("raw-", 0) != 0 || e.path().extension() != ".csv") continue;
    const auto n = e.file_size(ec);
    files.emplace_back(e.path().string(), n);
    total += n;
  }
  std::sort(files.begin(), files.end());  // names sort by start time
  for (const auto& [p, n] : files) {
    if (total <= opt_.max_total_bytes || p == path_) break;
    fs::remove(p, ec);
    total -= n;
    ++deleted_;
  }
}

void RawRecorder::write(const ImuSample& s) {
  if (failed_) return;
  if (!out_.is_open() || bytes_ >= opt_.max_file_bytes || s.has_gyro != gyro_ || s.has_mag != mag_) open_next(s);
  const auto before = out_.tellp();
  write_csv_sample(out_, s, gyro_, mag_);
  if (!out_) {
    failed_ = true;
    LogLine() << "paxsense-agent: raw recording stopped: cannot write " << path_ << " (disk full?); sampling goes on";
    return;
  }
  bytes_ += static_cast<std::uint64_t>(out_.tellp() - before);
}

}  // namespace paxsense::agent
