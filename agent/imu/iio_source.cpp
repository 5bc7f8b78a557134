#include "agent/imu/iio_source.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "common/util/log_line.hpp"
#include "common/util/time.hpp"

namespace paxsense::agent {

namespace fs = std::filesystem;

namespace {
std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::string s;
  std::getline(f, s);
  return s;
}

std::string find_device(const std::string& spec, const std::string& root) {
  if (fs::is_directory(spec)) return spec;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(root, ec))
    if (slurp(e.path() / "name") == spec) return e.path().string();
  throw ConfigError("'source.iio_device': no IIO device '" + spec + "' (not a directory, and no device of that name under " + root + ")");
}

double scale_of(const fs::path& p) {
  const std::string s = slurp(p);
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end == s.c_str() || !(v > 0)) throw std::runtime_error("IIO: unusable scale in " + p.string() + ": '" + s + "'");
  return v;
}

// Sets the device's rate to the smallest available one ≥ want, when the files allow it.
void set_rate(const fs::path& dir, double want) {
  for (const char* base : {"in_accel_sampling_frequency", "sampling_frequency"}) {
    const fs::path f = dir / base;
    if (!fs::exists(f)) continue;
    std::istringstream avail(slurp(dir / (std::string(base) + "_available")));
    double best = 0, v;
    while (avail >> v)
      if (v >= want && (best == 0 || v < best)) best = v;
    if (best == 0) return;
    std::ofstream o(f);
    o << best << "\n";
    if (!o) LogLine() << "paxsense-agent: IIO: cannot set " << f.string() << " to " << best << " Hz (kept the device's rate)";
    return;
  }
}
}  // namespace

IioSource::IioSource(const AgentConfig& cfg, const std::string& root) : rate_(cfg.source.rate_hz) {
  dir_ = find_device(cfg.source.iio_device, root);
  const fs::path d(dir_);
  const char* axes[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    const std::string f = (d / ("in_accel_" + std::string(axes[i]) + "_raw")).string();
    accel_fd_[i] = ::open(f.c_str(), O_RDONLY | O_CLOEXEC);
    if (accel_fd_[i] < 0) throw std::runtime_error("IIO: cannot open " + f + ": " + std::strerror(errno));
    const std::string g = (d / ("in_anglvel_" + std::string(axes[i]) + "_raw")).string();
    gyro_fd_[i] = ::open(g.c_str(), O_RDONLY | O_CLOEXEC);
  }
  accel_scale_ = scale_of(d / "in_accel_scale");
  if (gyro_fd_[0] >= 0 && fs::exists(d / "in_anglvel_scale")) gyro_scale_ = scale_of(d / "in_anglvel_scale");
  set_rate(d, rate_);
}

IioSource::~IioSource() {
  for (int fd : accel_fd_)
    if (fd >= 0) ::close(fd);
  for (int fd : gyro_fd_)
    if (fd >= 0) ::close(fd);
}

std::string IioSource::describe() const {
  return "IIO " + dir_ + " polled at " + std::to_string(static_cast<int>(rate_)) + " Hz (" + std::to_string(dropped_) + " samples dropped)";
}

double IioSource::read_value(int fd, const char* what) const {
  char buf[32];
  const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  if (n <= 0) throw std::runtime_error(std::string("IIO: cannot read ") + what + " of " + dir_ + ": " + (n < 0 ? std::strerror(errno) : "empty"));
  buf[n] = 0;
  char* end = nullptr;
  const double v = std::strtod(buf, &end);
  if (end == buf) throw std::runtime_error(std::string("IIO: ") + what + " of " + dir_ + " is not a number: '" + buf + "'");
  return v;
}

bool IioSource::read(ImuSample* out) {
  const double dt = 1.0 / rate_;
  if (t_start_ < 0) {
    t_start_ = monotonic_s();
  } else {
    const double due = t_start_ + static_cast<double>(count_) * dt;
    while (monotonic_s() < due) {
      if (stopping()) return false;
      std::this_thread::sleep_for(std::chrono::duration<double>(std::min(0.05, due - monotonic_s())));
    }
    const double late = monotonic_s() - due;
    if (late > 1.5 * dt) {  // polls were missed: count them and catch up with the clock
      const auto lost = static_cast<std::uint64_t>(std::floor(late / dt));
      dropped_ += lost;
      count_ += lost;
    }
  }
  if (stopping()) return false;
  const char* an[3] = {"in_accel_x_raw", "in_accel_y_raw", "in_accel_z_raw"};
  for (int i = 0; i < 3; ++i) out->accel_g[i] = read_value(accel_fd_[i], an[i]) * accel_scale_ / kStandardGravity;
  out->has_gyro = gyro_scale_ > 0;
  if (out->has_gyro) {
    const char* gn[3] = {"in_anglvel_x_raw", "in_anglvel_y_raw", "in_anglvel_z_raw"};
    for (int i = 0; i < 3; ++i) out->gyro_dps[i] = read_value(gyro_fd_[i], gn[i]) * gyro_scale_ * 180.0 / M_PI;
  }
  out->has_mag = false;
  out->time_s = t_start_ + static_cast<double>(count_++) * dt;
  return true;
}

}  // namespace paxsense::agent
