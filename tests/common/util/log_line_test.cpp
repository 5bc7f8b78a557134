#include "common/util/log_line.hpp"

#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/util/time.hpp"
#include "support/stderr_to_file.hpp"

using namespace paxsense;
using paxsense::testing::StderrToFile;

namespace {

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

}  // namespace

TEST_CASE("log lines: one line per call, a newline added once", "[util][log]") {
  const auto path = (std::filesystem::temp_directory_path() / ("paxsense_log_line_" + std::to_string(::getpid()))).string();
  {
    StderrToFile to(path);
    log_line("plain");
    log_line("with its newline\n");
    LogLine(Unstamped{}) << "built " << 42 << ' ' << 2.5 << " from parts";
    log_line(std::string(3000, 'x'));  // past the stack buffer
    LogLine() << "stamped";
  }
  const auto lines = lines_of(path);
  std::filesystem::remove(path);
  REQUIRE(lines.size() == 5);
  CHECK(lines[0] == "plain");
  CHECK(lines[1] == "with its newline");
  CHECK(lines[2] == "built 42 2.5 from parts");
  CHECK(lines[3] == std::string(3000, 'x'));
  // The time first: 2026-12-18T14:11:03.158Z, within a minute of now.
  REQUIRE(lines[4].size() == 24 + 1 + 7);
  CHECK(lines[4].substr(24) == " stamped");
  const auto t = parse_iso8601_ms(lines[4].substr(0, 24));
  REQUIRE(t);
  CHECK(std::abs(*t - utc_now_ms()) < 60000);
}

TEST_CASE("log lines: control characters inside a line are escaped, never a line of their own", "[util][log]") {
  const auto path = (std::filesystem::temp_directory_path() / ("paxsense_log_ctl_" + std::to_string(::getpid()))).string();
  {
    StderrToFile to(path);
    log_line("path=/x\nts=forged remote=6.6.6.6\n");
    log_line("a\rb\tc\x01" "d\x7f");
  }
  const auto lines = lines_of(path);
  std::filesystem::remove(path);
  REQUIRE(lines.size() == 2);
  CHECK(lines[0] == "path=/x\\nts=forged remote=6.6.6.6");
  CHECK(lines[1] == "a\\rb\\tc\\x01d\\x7F");
}

TEST_CASE("log values: one token, percent-encoded where a byte would split or fake a field", "[util][log]") {
  CHECK(log_value("/api/v1/cars/c1") == "/api/v1/cars/c1");
  CHECK(log_value("/x\nts=1 forged") == "/x%0Ats=1%20forged");
  CHECK(log_value("100%\"") == "100%25%22");
  CHECK(log_value("caf\xc3\xa9") == "caf%C3%A9");
  CHECK(log_value("") == "-");
}

TEST_CASE("log lines: concurrent threads' lines never interleave", "[util][log]") {
  // Eight threads each write 2 000 lines built from several `<<` pieces (an access-log line's
  // shape); every line must come back whole, once.
  const auto path = (std::filesystem::temp_directory_path() / ("paxsense_log_threads_" + std::to_string(::getpid()))).string();
  constexpr int kThreads = 8, kLines = 2000;
  {
    StderrToFile to(path);
    std::vector<std::thread> ts;
    for (int t = 0; t < kThreads; ++t)
      ts.emplace_back([t] {
        for (int i = 0; i < kLines; ++i)
          LogLine(Unstamped{}) << "t=" << t << " i=" << i << " pad=" << std::string(20 + (i * 7 + t) % 200, static_cast<char>('a' + t)) << " end";
      });
    for (auto& th : ts) th.join();
  }
  const auto lines = lines_of(path);
  std::filesystem::remove(path);
  REQUIRE(lines.size() == static_cast<std::size_t>(kThreads * kLines));
  std::set<std::pair<int, int>> seen;
  int malformed = 0;
  for (const auto& l : lines) {
    int t = -1, i = -1;
    char pad[512] = {};
    if (std::sscanf(l.c_str(), "t=%d i=%d pad=%511s", &t, &i, pad) != 3 || t < 0 || t >= kThreads || i < 0 || i >= kLines) {
      ++malformed;
      continue;
    }
    const std::string want = "t=" + std::to_string(t) + " i=" + std::to_string(i) + " pad=" +
                             std::string(20 + (i * 7 + t) % 200, static_cast<char>('a' + t)) + " end";
    if (l != want) ++malformed;
    seen.insert({t, i});
  }
  CHECK(malformed == 0);
  CHECK(seen.size() == static_cast<std::size_t>(kThreads * kLines));
}
