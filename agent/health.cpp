#include "agent/health.hpp"

#include <fstream>

namespace paxsense::agent {

std::optional<double> read_cpu_temp_c(const std::string& path) {
  std::ifstream f(path);
  long milli = 0;
  if (!(f >> milli) || milli < -50000 || milli > 200000) return std::nullopt;
  return static_cast<double>(milli) / 1000.0;
}

}  // namespace paxsense::agent
