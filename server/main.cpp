// paxsense-server: parse flags, start, serve until SIGINT/SIGTERM, stop gracefully; SIGHUP reloads
// the TLS certificate and key. Under systemd (Type=notify): READY once listening, watchdog pings
// while the I/O threads answer, RELOADING around a reload, STOPPING on the way out.
#include <pthread.h>
#include <signal.h>
#include <sys/resource.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

#include "common/daemon/systemd_notify.hpp"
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
  // Every connection is a file descriptor: 5 000 signage clients need more than the soft limit
  // of 1 024 that a shell or a systemd unit gives by default. The soft limit goes up to the hard
  // one (LimitNOFILE= in the unit sets both).
  if (rlimit lim{}; ::getrlimit(RLIMIT_NOFILE, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY && lim.rlim_cur < lim.rlim_max) {
    const rlim_t was = lim.rlim_cur;
    lim.rlim_cur = lim.rlim_max;
    if (::setrlimit(RLIMIT_NOFILE, &lim) == 0)
      LogLine() << "paxsense-server: open file limit raised from " << was << " to " << (lim.rlim_max == RLIM_INFINITY ? std::string("unlimited") : std::to_string(lim.rlim_max));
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
        daemon::notify_reloading();
        app.reload_tls();
        daemon::notify_ready(app.status_line());
      }
      LogLine() << "paxsense-server: signal " << sig << ", shutting down";
      daemon::notify_stopping();
      app.stop();
    });
    // Under systemd (Type=notify, WatchdogSec=): a ping at half the watchdog period while the I/O
    // threads take new work within a quarter of it (a wedged server stops the pings, and systemd
    // restarts it); the STATUS line follows the feed clients and the summaries stored.
    std::mutex wd_mu;
    std::condition_variable wd_cv;
    bool done = false;
    std::thread watchdog([&] {
      const double period = daemon::watchdog_interval_s();
      std::unique_lock l(wd_mu);
      while (!wd_cv.wait_for(l, std::chrono::duration<double>(period > 0 ? period / 2 : 15.0), [&] { return done; })) {
        l.unlock();
        if (period > 0 && app.responsive(period / 4)) daemon::notify_watchdog();
        try {
          daemon::notify_status(app.status_line());
        } catch (const std::exception&) {  // the database busy or gone: the next tick says it again
        }
        l.lock();
      }
    });
    daemon::notify_ready(app.status_line());
    app.run();
    {
      std::lock_guard l(wd_mu);
      done = true;
    }
    wd_cv.notify_all();
    watchdog.join();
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
