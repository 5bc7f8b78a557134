#include "agent/health.hpp"

#include <sys/timex.h>

#include <fstream>

namespace paxsense::agent {

std::optional<bool> wall_clock_synchronized() {
  timex t{};  // modes 0: read only
  const int state = ::ntp_adjtime(&t);
  if (state < 0) return std::nullopt;
  return state != TIME_ERROR && (t.status & STA_UNSYNC) == 0;
}

std::optional<double> read_cpu_temp_c(const std::string& path) {
  std::ifstream f(path);
  long milli = 0;
  if (!(f >> milli) || milli < -50000 || milli > 200000) return std::nullopt;
  return static_cast<double>(milli) / 1000.0;
}

}  // namespace paxsense::agent
