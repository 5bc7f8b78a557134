// paxsense-server: parse flags, start, serve until SIGINT/SIGTERM, stop gracefully; SIGHUP reloads
// the TLS certificate and key.
#include <pthread.h>
#include <signal.h>

#include <thread>

#include "common/util/flags.hpp"
#include "common/util/log_line.hpp"
#include "server/server_app.hpp"

int main(int argc, char** argv) {
  using namespace paxsense;
  std::unique_ptr<server::ServerConfig> cfg;
  try {
    cfg = server::parse_server_flags(argc, argv);
  } catch (const std::exception& e) {
    LogLine(Unstamped{}) << "paxsense-server: " << e.what();
    return 2;
  }
  if (!cfg) return 0;
  if (!cfg->backup_to.empty()) {
    try {
      server::backup_database(cfg->db_path, cfg->backup_to);
      LogLine() << "paxsense-server: backed up " << cfg->db_path << " to " << cfg->backup_to;
      return 0;
    } catch (const std::exception& e) {
      LogLine() << "paxsense-server: backup failed: " << e.what();
      return 1;
    }
  }
  // Signals are taken by one thread with sigwait; every other thread blocks them.
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  signal(SIGPIPE, SIG_IGN);
  try {
    server::ServerApp app(*cfg);
    std::thread waiter([&] {
      int sig = 0;
      // SIGHUP: the TLS certificate and key again (a renewal); SIGINT or SIGTERM: the stop.
      while (sigwait(&set, &sig) == 0 && sig == SIGHUP) {
        LogLine() << "paxsense-server: SIGHUP, reloading the TLS certificate";
        app.reload_tls();
      }
      LogLine() << "paxsense-server: signal " << sig << ", shutting down";
      app.stop();
    });
    app.run();
    // Wake the waiter if run() ended for another reason.
    pthread_kill(waiter.native_handle(), SIGTERM);
    waiter.join();
    LogLine() << "paxsense-server: stopped";
  } catch (const std::exception& e) {
    LogLine() << "paxsense-server: " << e.what();
    return 1;
  }
  return 0;
}
