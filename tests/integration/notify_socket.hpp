#pragma once
// The socket systemd listens on for a Type=notify service (NOTIFY_SOCKET), made by a test: a
// datagram socket at a path, and the messages that arrive on it.

#include <filesystem>
#include <string>

namespace paxsense::testing {

class NotifySocket {
 public:
  explicit NotifySocket(const std::filesystem::path& path);  // binds it (REQUIREs success)
  ~NotifySocket();
  NotifySocket(const NotifySocket&) = delete;
  NotifySocket& operator=(const NotifySocket&) = delete;
  const std::filesystem::path& path() const { return path_; }
  // Datagrams received until `want` appears in what arrived since the last clear(), or timeout_s
  // passes; true when it appeared.
  bool wait_for(const std::string& want, double timeout_s);
  // What arrived since the last clear(), one datagram per line.
  const std::string& received() const { return got_; }
  void clear() { got_.clear(); }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  std::string got_;
};

}  // namespace paxsense::testing
