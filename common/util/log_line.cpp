#include "common/util/log_line.hpp"

#include <unistd.h>

#include <cerrno>
#include <string>

#include "common/util/time.hpp"

namespace paxsense {

namespace {

void write_all(const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(2, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return;  // stderr closed or full: the line is dropped
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

}  // namespace

void log_line(std::string_view line) {
  if (!line.empty() && line.back() == '\n') return write_all(line.data(), line.size());
  // The newline in the same write as the text: a short line on the stack, a long one on the heap.
  char buf[512];
  if (line.size() < sizeof buf) {
    line.copy(buf, line.size());
    buf[line.size()] = '\n';
    return write_all(buf, line.size() + 1);
  }
  std::string s;
  s.reserve(line.size() + 1);
  s.append(line).push_back('\n');
  write_all(s.data(), s.size());
}

LogLine::LogLine() { os_ << format_iso8601_ms(utc_now_ms()) << ' '; }

}  // namespace paxsense
