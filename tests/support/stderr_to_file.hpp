#pragma once
// Test support: standard error sent to a file for a scope's lifetime (as a shell's `2> file`
// does), then put back — for the log lines a test reads.

#include <fcntl.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <string>

namespace paxsense::testing {

struct StderrToFile {
  explicit StderrToFile(const std::string& path) {
    saved = ::dup(2);
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    REQUIRE(fd >= 0);
    ::dup2(fd, 2);
    ::close(fd);
  }
  ~StderrToFile() {
    ::dup2(saved, 2);
    ::close(saved);
  }
  StderrToFile(const StderrToFile&) = delete;
  StderrToFile& operator=(const StderrToFile&) = delete;
  int saved;
};

}  // namespace paxsense::testing
