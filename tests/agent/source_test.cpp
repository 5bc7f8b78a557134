#include "agent/imu/source.hpp"

#include <unistd.h>

#include <catch2/catch.hpp>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "support/stderr_to_file.hpp"

using namespace paxsense::agent;
using paxsense::testing::StderrToFile;

namespace {
std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
}  // namespace

TEST_CASE("ride times follow the wall clock once it is set, and a step is logged", "[source][clock]") {
  // A Pi booted on fake-hwclock's saved time, 3 h 20 min behind, until NTP steps the clock.
  std::atomic<std::int64_t> offset{1'796'000'000'000 - 12'000'000};
  MonotonicUtc utc([&] { return offset.load(); });
  const auto log = (std::filesystem::temp_directory_path() / ("paxsense_source_test_" + std::to_string(::getpid()))).string();
  {
    StderrToFile to(log);
    CHECK(utc.utc_ms(100.0) == offset + 100'000);
    offset += 250;  // slewed: followed, not reported
    CHECK(utc.utc_ms(101.5) == offset + 101'500);
    offset += 12'000'000;  // NTP's step
    const std::int64_t start = utc.utc_ms(200.0), end = utc.utc_ms(260.0);
    CHECK(start == 1'796'000'000'000 + 250 + 200'000);
    CHECK(end - start == 60'000);  // the ride's own duration
    CHECK(utc.utc_ms(300.0) == offset + 300'000);
  }
  const std::string text = slurp(log);
  std::filesystem::remove(log);
  CHECK(text.find("the wall clock moved by +12000.0 s") != std::string::npos);
  // Once per move: the later calls at the same offset say nothing.
  CHECK(text.find("moved by") == text.rfind("moved by"));
}

TEST_CASE("the system's clocks give UTC near now", "[source][clock]") {
  MonotonicUtc utc;
  const auto now = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  const double mono = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  CHECK(std::llabs(utc.utc_ms(mono) - now) < 1000);
}
