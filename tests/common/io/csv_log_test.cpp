#include "common/io/csv_log.hpp"

#include <catch2/catch.hpp>
#include <sstream>

using namespace paxsense;

namespace {
std::string error_of(const std::string& text) {
  std::istringstream in(text);
  try {
    read_csv_log(in);
  } catch (const CsvError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("CSV log round-trips with optional gyro", "[csv]") {
  std::ostringstream out;
  write_csv_header(out, true, false);
  ImuSample s;
  s.time_s = 0.01;
  s.accel_g[2] = 1.0123;
  s.gyro_dps[1] = -0.5;
  write_csv_sample(out, s, true, false);
  s.time_s = 0.02;
  write_csv_sample(out, s, true, false);
  std::istringstream in(out.str());
  const auto v = read_csv_log(in);
  REQUIRE(v.size() == 2);
  CHECK(v[0].has_gyro);
  CHECK_FALSE(v[0].has_mag);
  CHECK(v[1].time_s == Approx(0.02));
  CHECK(v[0].accel_g[2] == Approx(1.0123));
  CHECK(v[0].gyro_dps[1] == Approx(-0.5));
}

TEST_CASE("CSV reader accepts mag columns and blank lines", "[csv]") {
  std::istringstream in(
      "time_s,accel_x_g,accel_y_g,accel_z_g,mag_x_uT,mag_y_uT,mag_z_uT\r\n0,0,0,1,10,20,30\r\n\r\n0.01,0,0,1,10,20,31\r\n");
  const auto v = read_csv_log(in);
  REQUIRE(v.size() == 2);
  CHECK(v[1].has_mag);
  CHECK(v[1].mag_ut[2] == 31);
}

TEST_CASE("CSV reader names the line and the problem", "[csv]") {
  CHECK(error_of("").find("empty log") != std::string::npos);
  CHECK(error_of("time,ax,ay,az\n").find("line 1") != std::string::npos);
  CHECK(error_of("time_s,accel_x_g,accel_y_g,accel_z_g\n").find("no samples") != std::string::npos);
  CHECK(error_of("time_s,accel_x_g,accel_y_g,accel_z_g\n0,0,0\n").find("line 2: expected 4 columns") != std::string::npos);
  CHECK(error_of("time_s,accel_x_g,accel_y_g,accel_z_g\n0,0,x,1\n").find("not a finite number") != std::string::npos);
  CHECK(error_of("time_s,accel_x_g,accel_y_g,accel_z_g\n0,0,0,1\n0,0,0,1\n").find("does not increase") != std::string::npos);
  CHECK(error_of("time_s,accel_x_g,accel_y_g,accel_z_g,extra\n0,0,0,1,2\n").find("unexpected column") != std::string::npos);
  CHECK(error_of("time_s,accel_x_g,accel_y_g,accel_z_g\n0,0,0,nan\n").find("finite") != std::string::npos);
}
