#include "agent/raw_recorder.hpp"

#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "common/io/csv_log.hpp"

using namespace paxsense;
using namespace paxsense::agent;
namespace fs = std::filesystem;

TEST_CASE("raw recorder: CSV files in the log format, rotated at the file cap, oldest deleted at the total cap", "[agent][recorder]") {
  const fs::path dir = fs::temp_directory_path() / ("paxsense-raw-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  RecorderOptions o;
  o.dir = dir.string();
  o.max_file_bytes = 20000;
  o.max_total_bytes = 65000;
  {
    // One file a "second" of UTC so names differ: times 0.01 s apart, 100 s of samples.
    RawRecorder r(o, [](double t) { return static_cast<std::int64_t>(1796000000000 + t * 1000 * 100); });
    ImuSample s;
    for (int i = 0; i < 10000; ++i) {
      s.time_s = i * 0.01;
      s.accel_g[2] = 1.0 + 0.001 * (i % 7);
      r.write(s);
    }
    CHECK_FALSE(r.failed());
    CHECK(r.files_deleted() > 0);
  }
  std::vector<fs::path> files;
  std::uintmax_t total = 0;
  for (const auto& e : fs::directory_iterator(dir)) files.push_back(e.path()), total += e.file_size();
  std::sort(files.begin(), files.end());
  REQUIRE(files.size() >= 3);
  CHECK(total <= 65000 + 20000);  // the cap, give or take the file being written
  for (const auto& f : files) {
    CHECK(f.filename().string().rfind("raw-", 0) == 0);
    CHECK(fs::file_size(f) <= 20000 + 200);
  }
  // The newest file reads back with the project's CSV reader and ends with the last sample.
  std::ifstream in(files.back());
  CsvLogReader rd(in);
  ImuSample x, last;
  std::size_t n = 0;
  while (rd.next(&x)) last = x, ++n;
  CHECK(n > 100);
  CHECK(last.time_s == Approx(99.99));
  fs::remove_all(dir);
}
