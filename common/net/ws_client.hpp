#pragma once
// Blocking websocket client over TLS (wss via an https:// base URL) or plain TCP, for the
// paxsense CLI's feed watcher and for tests. Every call has a timeout; nothing hangs.
//
// Errors: connect/handshake/transport failures throw HttpError (an HTTP refusal of the upgrade
// carries its status in the message and in refused_status()). A close from the server ends
// reads: read() returns nullopt and close_code() says why. Not thread-safe.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "common/net/http_client.hpp"

namespace paxsense::net {

class WsClient {
 public:
  // Connects to base_url (as HttpClientOptions) and upgrades `target` (path and query).
  WsClient(const HttpClientOptions& opt, const std::string& target, const std::map<std::string, std::string>& headers = {});
  ~WsClient();
  WsClient(const WsClient&) = delete;
  WsClient& operator=(const WsClient&) = delete;

  void send(const std::string& text);
  // The next text message within timeout_s; nullopt on timeout or when the connection closed.
  std::optional<std::string> read(double timeout_s);
  bool is_open() const;
  // The close code the server sent (0 until it closed).
  std::uint16_t close_code() const;
  std::string close_reason() const;
  // Sends a close frame (1000) and waits up to 2 s for the answer.
  void close();
  // When the upgrade was refused with an HTTP response: its status (constructor threw).
  static int refused_status(const HttpError& e);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace paxsense::net
