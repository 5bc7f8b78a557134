#pragma once
// paxsense-server as a library: start-up (database, admin key, TLS) from a ServerConfig
// (server_flags.hpp), serving and graceful shutdown. main.cpp only wires argv and signals to this.

#include <memory>
#include <string>

#include "server/server_flags.hpp"

namespace paxsense::server {

// Online copy of the database with SQLite's backup API (safe while a server writes to it).
// Throws std::runtime_error.
void backup_database(const std::string& db_path, const std::string& out_path);

class ServerApp {
 public:
  // Opens the database, migrates, provisions the admin key file, loads TLS, binds the port.
  // Throws std::runtime_error with a one-line reason on any failure.
  explicit ServerApp(const ServerConfig& cfg);
  ~ServerApp();
  unsigned short port() const;
  void run();   // until stop()
  void stop();  // safe from any thread (not from a signal handler)
  // Reads the TLS certificate and key files again for new connections (open ones keep theirs);
  // logs the certificate or why it was refused, in which case the current one stays. Safe from
  // any thread (not from a signal handler). False when refused or serving plain HTTP.
  bool reload_tls();
  // Whether the server takes new work within timeout_s (HttpServer::responsive), for the
  // systemd watchdog. Safe from any thread.
  bool responsive(double timeout_s);
  // One line for systemd's STATUS: the websocket clients and summaries stored.
  std::string status_line();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace paxsense::server
