#pragma once
// Log lines to standard error, each in one write(2) call, so that lines from concurrent threads
// (the server's I/O threads, the agent's sampler and uploader) never interleave. std::cerr is
// unbuffered: every `<<` of a line was a write of its own, and two threads' pieces mixed
// mid-line.
//
// The kernel keeps one write() whole: to a pipe (journald, a shell's redirect) up to PIPE_BUF,
// 4 096 bytes; to a file at the file's offset (the agent's --log-file, opened O_APPEND). A line
// longer than that, or a write the kernel cuts short, is continued where it stopped and may then
// interleave. A '\n' is added unless the line ends with one. A write interrupted by a signal is
// retried; an error (standard error closed, disk full) drops the line: logging never fails or
// throws to its caller.
//
// One event, one line: a control character inside the line (a client's "%0A" in a request path,
// decoded, would otherwise start a forged line) is written escaped — \n, \r, \t, or \xHH for the
// other bytes below 0x20 and 0x7F.

#include <sstream>
#include <string>
#include <string_view>

namespace paxsense {

void log_line(std::string_view line);

// A value for a key=value log field that stays one token: spaces, '%', '"', control characters
// and non-ASCII bytes are percent-encoded (%20, %25, %22, %0A, %C3…), so the original is
// recoverable; an empty value is "-".
std::string log_value(std::string_view v);

// A line built with `<<` and written by log_line when the expression ends, after the time (UTC,
// ISO 8601 with milliseconds) so that a log file says when:
//   LogLine() << "paxsense-server: retention deleted " << n << " summaries";
//   → 2026-12-18T14:11:03.158Z paxsense-server: retention deleted 5000 summaries
// LogLine(Unstamped{}) writes the text alone (a command line's usage error).
struct Unstamped {};

class LogLine {
 public:
  LogLine();
  explicit LogLine(Unstamped) {}
  LogLine(const LogLine&) = delete;
  LogLine& operator=(const LogLine&) = delete;
  ~LogLine() { log_line(os_.view()); }

  template <class T>
  LogLine& operator<<(const T& v) {
    os_ << v;
    return *this;
  }

 private:
  std::ostringstream os_;
};

}  // namespace paxsense
