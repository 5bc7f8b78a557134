#include "common/io/csv_log.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string_view>

namespace paxsense {
namespace {

const char* const kBase[] = {"time_s", "accel_x_g", "accel_y_g", "accel_z_g"};
const char* const kGyro[] = {"gyro_x_dps", "gyro_y_dps", "gyro_z_dps"};
const char* const kMag[] = {"mag_x_uT", "mag_y_uT", "mag_z_uT"};

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    std::size_t comma = line.find(',', start);
    std::string_view f = line.substr(start, comma == std::string_view::npos ? line.npos : comma - start);
    while (!f.empty() && (f.front() == ' ' || f.front() == '\t')) f.remove_prefix(1);
    while (!f.empty() && (f.back() == ' ' || f.back() == '\t' || f.back() == '\r')) f.remove_suffix(1);
    out.push_back(f);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

[[noreturn]] void fail(long line, const std::string& what) {
  throw CsvError("line " + std::to_string(line) + ": " + what);
}

}  // namespace

CsvLogReader::CsvLogReader(std::istream& in) : in_(in) {
  std::string header;
  do {
    if (!std::getline(in_, header)) throw CsvError("empty log: no header line");
    ++line_;
  } while (header.find_first_not_of(" \t\r") == std::string::npos);
  if (header.size() >= 3 && static_cast<unsigned char>(header[0]) == 0xEF) header.erase(0, 3);  // BOM
  auto cols = split(header);
  if (cols.size() < 4) fail(line_, "header must start with time_s,accel_x_g,accel_y_g,accel_z_g");
  for (int i = 0; i < 4; ++i)
    if (cols[i] != kBase[i])
      fail(line_, "header column " + std::to_string(i + 1) + " is '" + std::string(cols[i]) +
                      "', expected '" + kBase[i] + "'");
  std::size_t c = 4;
  auto group = [&](const char* const names[3], bool* flag) {
    if (c < cols.size() && cols[c] == names[0]) {
      for (int i = 0; i < 3; ++i)
        if (c + i >= cols.size() || cols[c + i] != names[i])
          fail(line_, std::string("header: expected '") + names[i] + "'");
      *flag = true;
      c += 3;
    }
  };
  group(kGyro, &has_gyro_);
  group(kMag, &has_mag_);
  if (c != cols.size()) fail(line_, "header: unexpected column '" + std::string(cols[c]) + "'");
  columns_ = c;
}

bool CsvLogReader::next(ImuSample* out) {
  while (std::getline(in_, buf_)) {
    ++line_;
    if (buf_.find_first_not_of(" \t\r") == std::string::npos) continue;
    auto f = split(buf_);
    if (f.size() != columns_)
      fail(line_, "expected " + std::to_string(columns_) + " columns, found " + std::to_string(f.size()));
    double v[10];
    for (std::size_t i = 0; i < columns_; ++i) {
      const char* b = f[i].data();
      const char* e = b + f[i].size();
      auto [p, ec] = std::from_chars(b, e, v[i]);
      if (ec != std::errc() || p != e || !std::isfinite(v[i]))
        fail(line_, "column " + std::to_string(i + 1) + " is not a finite number: '" + std::string(f[i]) + "'");
    }
    if (any_ && !(v[0] > last_time_))
      fail(line_, "time_s does not increase (" + std::to_string(v[0]) + " after " + std::to_string(last_time_) + ")");
    any_ = true;
    last_time_ = v[0];
    ImuSample s;
    s.time_s = v[0];
    for (int i = 0; i < 3; ++i) s.accel_g[i] = v[1 + i];
    std::size_t c = 4;
    if (has_gyro_) {
      for (int i = 0; i < 3; ++i) s.gyro_dps[i] = v[c + i];
      s.has_gyro = true;
      c += 3;
    }
    if (has_mag_) {
      for (int i = 0; i < 3; ++i) s.mag_ut[i] = v[c + i];
      s.has_mag = true;
    }
    *out = s;
    return true;
  }
  if (in_.bad()) fail(line_, "read error");
  return false;
}

std::vector<ImuSample> read_csv_log(std::istream& in) {
  CsvLogReader r(in);
  std::vector<ImuSample> out;
  ImuSample s;
  while (r.next(&s)) out.push_back(s);
  if (out.empty()) throw CsvError("empty log: header but no samples");
  return out;
}

std::vector<ImuSample> read_csv_log_file(const std::string& path) {
  if (path == "-") return read_csv_log(std::cin);
  std::ifstream f(path);
  if (!f) throw CsvError("cannot open '" + path + "'");
  try {
    return read_csv_log(f);
  } catch (const CsvError& e) {
    throw CsvError(path + ": " + e.what());
  }
}

void write_csv_header(std::ostream& out, bool gyro, bool mag) {
  out << "time_s,accel_x_g,accel_y_g,accel_z_g";
  if (gyro) out << ",gyro_x_dps,gyro_y_dps,gyro_z_dps";
  if (mag) out << ",mag_x_uT,mag_y_uT,mag_z_uT";
  out << '\n';
}

void write_csv_sample(std::ostream& out, const ImuSample& s, bool gyro, bool mag) {
  char buf[320];
  int n = std::snprintf(buf, sizeof buf, "%.6f,%.7g,%.7g,%.7g", s.time_s, s.accel_g[0], s.accel_g[1], s.accel_g[2]);
  out.write(buf, n);
  if (gyro) {
    n = std::snprintf(buf, sizeof buf, ",%.6g,%.6g,%.6g", s.gyro_dps[0], s.gyro_dps[1], s.gyro_dps[2]);
    out.write(buf, n);
  }
  if (mag) {
    n = std::snprintf(buf, sizeof buf, ",%.6g,%.6g,%.6g", s.mag_ut[0], s.mag_ut[1], s.mag_ut[2]);
    out.write(buf, n);
  }
  out << '\n';
}

}  // namespace paxsense
