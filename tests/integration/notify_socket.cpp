#include "integration/notify_socket.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstring>
#include <thread>

namespace paxsense::testing {

NotifySocket::NotifySocket(const std::filesystem::path& path) : path_(path) {
  std::filesystem::remove(path_);
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  REQUIRE(fd_ >= 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path_.c_str(), sizeof addr.sun_path - 1);
  REQUIRE(::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0);
}

NotifySocket::~NotifySocket() {
  ::close(fd_);
  std::error_code ec;
  std::filesystem::remove(path_, ec);
}

bool NotifySocket::wait_for(const std::string& want, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (got_.find(want) == std::string::npos && std::chrono::steady_clock::now() < end) {
    char buf[4096];
    const ssize_t n = ::recv(fd_, buf, sizeof buf - 1, MSG_DONTWAIT);
    if (n > 0) {
      got_.append(buf, static_cast<std::size_t>(n));
      got_.push_back('\n');
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  return got_.find(want) != std::string::npos;
}

}  // namespace paxsense::testing
