#include "server/process_stats.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "server/metrics.hpp"

namespace paxsense::server {
namespace {

// The fields of /proc/self/stat after the command name (which may hold spaces and parentheses):
// fields[0] is the state, field 3 of proc(5); fields[k] is field k + 3.
std::vector<std::string> stat_fields() {
  std::ifstream f("/proc/self/stat");
  std::string all((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const auto close = all.rfind(')');
  std::vector<std::string> out;
  if (close == std::string::npos) return out;
  std::istringstream in(all.substr(close + 1));
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

// The boot time (Unix seconds) from /proc/stat's btime; 0 when unknown.
double boot_time_s() {
  std::ifstream f("/proc/stat");
  for (std::string key; f >> key;) {
    if (key == "btime") {
      double v = 0;
      f >> v;
      return v;
    }
    f.ignore(1 << 20, '\n');
  }
  return 0;
}

}  // namespace

std::string process_metrics() {
  std::string o;
  const double tick = static_cast<double>(::sysconf(_SC_CLK_TCK));
  const double page = static_cast<double>(::sysconf(_SC_PAGESIZE));
  const auto f = stat_fields();
  // proc(5): utime 14, stime 15, starttime 22, vsize 23, rss 24.
  if (f.size() > 21 && tick > 0) {
    o += exposition("process_cpu_seconds_total", "counter", "User and system CPU time spent in seconds.", (std::stod(f[11]) + std::stod(f[12])) / tick);
    if (const double boot = boot_time_s(); boot > 0)
      o += exposition("process_start_time_seconds", "gauge", "Start time of the process since the Unix epoch in seconds.", boot + std::stod(f[19]) / tick);
    o += exposition("process_virtual_memory_bytes", "gauge", "Virtual memory size in bytes.", std::stod(f[20]));
    o += exposition("process_resident_memory_bytes", "gauge", "Resident memory size in bytes.", std::stod(f[21]) * page);
  }
  std::error_code ec;
  double fds = 0;
  for (auto it = std::filesystem::directory_iterator("/proc/self/fd", ec); !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) ++fds;
  if (!ec) o += exposition("process_open_fds", "gauge", "Number of open file descriptors.", fds);
  rlimit lim{};
  if (::getrlimit(RLIMIT_NOFILE, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY)
    o += exposition("process_max_fds", "gauge", "Maximum number of open file descriptors.", static_cast<double>(lim.rlim_cur));
  return o;
}

}  // namespace paxsense::server
