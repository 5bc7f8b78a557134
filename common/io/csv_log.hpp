#pragma once
// Reading and writing the paxsense CSV log format (DESIGN.md, "Contracts").
//
// Header: time_s,accel_x_g,accel_y_g,accel_z_g then optionally gyro_x_dps,gyro_y_dps,gyro_z_dps
// and/or mag_x_uT,mag_y_uT,mag_z_uT, in that order. One sample per line, time strictly increasing.
//
// Errors: every reader function throws CsvError whose what() is one line naming the line number
// and the problem (no header, wrong columns, non-numeric field, non-monotonic time, empty log).

#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/io/imu_sample.hpp"

namespace paxsense {

class CsvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Streaming reader: parses one line at a time so multi-hour logs need no memory.
class CsvLogReader {
 public:
  // Reads and validates the header immediately. The stream must outlive the reader.
  explicit CsvLogReader(std::istream& in);

  // Reads the next sample into *out. Returns false at end of input.
  bool next(ImuSample* out);

  bool has_gyro() const { return has_gyro_; }
  bool has_mag() const { return has_mag_; }
  long line_number() const { return line_; }

 private:
  std::istream& in_;
  bool has_gyro_ = false;
  bool has_mag_ = false;
  long line_ = 0;
  std::size_t columns_ = 4;
  double last_time_ = 0.0;
  bool any_ = false;
  std::string buf_;
};

// Reads a whole log. Throws CsvError on bad input, including a log with no samples.
std::vector<ImuSample> read_csv_log(std::istream& in);
// "-" means standard input.
std::vector<ImuSample> read_csv_log_file(const std::string& path);

// Writes the header for the given optional channels.
void write_csv_header(std::ostream& out, bool gyro, bool mag);
// Writes one sample (only the channels announced in the header).
void write_csv_sample(std::ostream& out, const ImuSample& s, bool gyro, bool mag);

}  // namespace paxsense
