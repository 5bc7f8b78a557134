#include "integration/process.hpp"

#include <netinet/in.h>
#include <sys/socket.h>

#include <cstdio>

namespace paxsense::testing {

int free_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  const int port = ntohs(a.sin_port);
  ::close(s);
  return port;
}

std::pair<std::optional<int>, std::string> run_to_end(const std::vector<std::string>& argv, const std::string& log_path, double timeout_s) {
  std::optional<int> rc;
  std::string out;
  {
    Process p(argv, log_path);
    rc = p.wait(timeout_s);
    out = p.log();
  }  // killed here if it did not end
  std::remove(log_path.c_str());
  return {rc, out};
}

}  // namespace paxsense::testing
