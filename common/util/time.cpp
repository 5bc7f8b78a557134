#include "common/util/time.hpp"

#include <cstdio>
#include <ctime>

namespace paxsense {

std::int64_t utc_now_ms() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000 + ts.tv_nsec / 1000000;
}

namespace {
double seconds_of(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}
}  // namespace

double monotonic_s() { return seconds_of(CLOCK_MONOTONIC); }

double thread_cpu_s() { return seconds_of(CLOCK_THREAD_CPUTIME_ID); }

std::string format_iso8601_ms(std::int64_t utc_ms) {
  std::int64_t secs = utc_ms >= 0 ? utc_ms / 1000 : (utc_ms - 999) / 1000;
  int ms = static_cast<int>(utc_ms - secs * 1000);
  time_t t = static_cast<time_t>(secs);
  tm g{};
  gmtime_r(&t, &g);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", g.tm_year + 1900, g.tm_mon + 1, g.tm_mday,
                g.tm_hour, g.tm_min, g.tm_sec, ms);
  return buf;
}

std::optional<std::int64_t> parse_iso8601_ms(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("0123456789") == std::string::npos && s.size() <= 15)
    return std::stoll(s);
  int y, mo, d, h, mi, sec, n = 0;
  if (std::sscanf(s.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d%n", &y, &mo, &d, &h, &mi, &sec, &n) != 6) return std::nullopt;
  std::size_t pos = static_cast<std::size_t>(n);
  int ms = 0;
  if (pos < s.size() && s[pos] == '.') {
    ++pos;
    int digits = 0;
    while (pos < s.size() && s[pos] >= '0' && s[pos] <= '9') {
      if (digits < 3) ms = ms * 10 + (s[pos] - '0');
      ++digits;
      ++pos;
    }
    if (digits == 0) return std::nullopt;
    for (int k = digits; k < 3; ++k) ms *= 10;
  }
  if (pos + 1 != s.size() || s[pos] != 'Z') return std::nullopt;
  if (mo < 1 || mo > 12 || d < 1 || d > 31 || h > 23 || mi > 59 || sec > 60) return std::nullopt;
  tm g{};
  g.tm_year = y - 1900;
  g.tm_mon = mo - 1;
  g.tm_mday = d;
  g.tm_hour = h;
  g.tm_min = mi;
  g.tm_sec = sec;
  return static_cast<std::int64_t>(timegm(&g)) * 1000 + ms;
}

namespace {
constexpr const char* kDays[] = {"Sun", "Mon", "Tue", "Wed", "Thu", "Fri", "Sat"};
constexpr const char* kMonths[] = {"Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec"};
}  // namespace

std::string format_http_date(std::int64_t utc_ms) {
  const time_t t = static_cast<time_t>(utc_ms >= 0 ? utc_ms / 1000 : (utc_ms - 999) / 1000);
  tm g{};
  gmtime_r(&t, &g);
  char buf[40];
  std::snprintf(buf, sizeof buf, "%s, %02d %s %04d %02d:%02d:%02d GMT", kDays[g.tm_wday], g.tm_mday, kMonths[g.tm_mon],
                g.tm_year + 1900, g.tm_hour, g.tm_min, g.tm_sec);
  return buf;
}

std::optional<std::int64_t> parse_http_date(const std::string& s) {
  char wd[4] = {}, mon[4] = {};
  int d, y, h, mi, sec, n = 0;
  if (s.size() != 29 || std::sscanf(s.c_str(), "%3s, %2d %3s %4d %2d:%2d:%2d GMT%n", wd, &d, mon, &y, &h, &mi, &sec, &n) != 7 ||
      n != 29)
    return std::nullopt;
  int m = -1;
  for (int i = 0; i < 12; ++i)
    if (std::string(mon) == kMonths[i]) m = i;
  if (m < 0 || d < 1 || d > 31 || h > 23 || mi > 59 || sec > 60) return std::nullopt;
  tm g{};
  g.tm_year = y - 1900;
  g.tm_mon = m;
  g.tm_mday = d;
  g.tm_hour = h;
  g.tm_min = mi;
  g.tm_sec = sec;
  return static_cast<std::int64_t>(timegm(&g)) * 1000;
}

}  // namespace paxsense
