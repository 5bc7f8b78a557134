#include "common/util/log_line.hpp"

#include <unistd.h>

#include <cerrno>
#include <string>

#include "common/util/time.hpp"

namespace paxsense {

namespace {

constexpr char kHex[] = "0123456789ABCDEF";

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

bool is_control(unsigned char c) { return c < 0x20 || c == 0x7f; }

// The line with its control characters escaped (log_line.hpp), and a newline.
std::string escaped(std::string_view line) {
  std::string s;
  s.reserve(line.size() + 16);
  for (const char ch : line) {
    const auto c = static_cast<unsigned char>(ch);
    if (!is_control(c)) {
      s.push_back(ch);
      continue;
    }
    s.push_back('\\');
    if (c == '\n') s.push_back('n');
    else if (c == '\r') s.push_back('r');
    else if (c == '\t') s.push_back('t');
    else s.push_back('x'), s.push_back(kHex[c >> 4]), s.push_back(kHex[c & 15]);
  }
  s.push_back('\n');
  return s;
}

}  // namespace

std::string log_value(std::string_view v) {
  if (v.empty()) return "-";
  std::string s;
  s.reserve(v.size());
  for (const char ch : v) {
    const auto c = static_cast<unsigned char>(ch);
    if (c <= 0x20 || c >= 0x7f || c == '%' || c == '"') s.push_back('%'), s.push_back(kHex[c >> 4]), s.push_back(kHex[c & 15]);
    else s.push_back(ch);
  }
  return s;
}

void log_line(std::string_view line) {
  if (!line.empty() && line.back() == '\n') line.remove_suffix(1);
  for (const char ch : line)
    if (is_control(static_cast<unsigned char>(ch))) {
      const std::string s = escaped(line);
      return write_all(s.data(), s.size());
    }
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
