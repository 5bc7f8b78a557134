// paxsense-agent: parse flags, load the config, run until drained or SIGINT/SIGTERM.
// Under systemd (Type=notify): READY once running, watchdog pings while the sensor delivers,
// STOPPING on the way out. SIGHUP reopens --log-file (for log rotation).
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <mutex>

#include <iostream>
#include <thread>

#include "agent/agent.hpp"
#include "agent/config.hpp"
#include "common/daemon/systemd_notify.hpp"
#include "common/util/flags.hpp"
#include "common/util/log_line.hpp"
#include "common/util/version.hpp"

int main(int argc, char** argv) {
  using namespace paxsense;
  Flags f("paxsense-agent [--config FILE] [options]",
          "The paxsense car agent: samples the IMU, summarises each ride's vibration as a PSD, keeps the summaries\n"
          "in a durable spool and uploads them to the fleet server over HTTPS.");
  f.value("config", "FILE", "agent configuration (JSON)", "/etc/paxsense/agent.json")
      .toggle("check-config", "validate the configuration, print a one-line verdict and exit")
      .toggle("exit-when-drained", "with a replay or finite simulator source: exit 0 once all is uploaded")
      .value("log-file", "FILE", "append the log to FILE instead of stderr; SIGHUP reopens it (default: stderr, for journald)")
      .toggle("version", "print the version and exit")
      .toggle("help", "show this help");
  try {
    f.parse(argc, argv);
  } catch (const FlagError& e) {
    LogLine(Unstamped{}) << "paxsense-agent: " << e.what();
    return 2;
  }
  if (f.has("help")) {
    std::cout << f.help_text();
    return 0;
  }
  if (f.has("version")) {
    std::cout << "paxsense-agent " << kVersion << "\n";
    return 0;
  }
  agent::AgentConfig cfg;
  try {
    cfg = agent::load_agent_config(f.get("config"));
  } catch (const std::exception& e) {
    LogLine() << "paxsense-agent: " << e.what();
    return 2;
  }
  if (f.has("check-config")) {
    std::cout << "config ok: car " << cfg.car_id << ", device " << cfg.device_id << ", source " << cfg.source.type << "\n";
    return 0;
  }
  const std::string log_file = f.get("log-file");
  auto open_log = [&log_file]() -> bool {
    const int fd = ::open(log_file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0640);
    if (fd < 0) {
      LogLine() << "paxsense-agent: cannot open log file '" << log_file << "': " << std::strerror(errno);
      return false;
    }
    ::dup2(fd, 2);
    ::close(fd);
    return true;
  };
  if (!log_file.empty() && !open_log()) return 2;
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGHUP);
  sigaddset(&set, SIGUSR1);  // internal: wakes the signal thread at exit
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  signal(SIGPIPE, SIG_IGN);
  try {
    agent::AgentOptions opt;
    opt.exit_when_drained = f.has("exit-when-drained");
    agent::Agent a(cfg, opt);
    std::thread waiter([&] {
      while (true) {
        int sig = 0;
        sigwait(&set, &sig);
        if (sig == SIGUSR1) return;
        if (sig == SIGHUP) {
          if (!log_file.empty() && open_log()) LogLine() << "paxsense-agent: SIGHUP: log file reopened";
          continue;
        }
        LogLine() << "paxsense-agent: signal " << sig << ", flushing and stopping";
        daemon::notify_stopping();
        a.stop();
      }
    });
    // Watchdog: ping at half of WatchdogSec while the sensor delivers (a wedged sampling path
    // stops the pings and systemd restarts the agent); the STATUS line follows the health.
    std::mutex wd_mu;
    std::condition_variable wd_cv;
    bool done = false;
    std::thread watchdog([&] {
      const double every = daemon::watchdog_interval_s() / 2;
      std::unique_lock l(wd_mu);
      while (!wd_cv.wait_for(l, std::chrono::duration<double>(every > 0 ? every : 5.0), [&] { return done; })) {
        const agent::Health h = a.health();
        if (every > 0 && (h.sensor_status == "ok" || h.sensor_status == "starting" || h.sensor_status == "ended")) daemon::notify_watchdog();
        daemon::notify_status("sensor " + h.sensor_status + ", " + std::to_string(h.dropped_samples) + " samples dropped");
      }
    });
    daemon::notify_ready(a.describe());
    const int rc = a.run();
    daemon::notify_stopping();
    {
      std::lock_guard l(wd_mu);
      done = true;
    }
    wd_cv.notify_all();
    watchdog.join();
    pthread_kill(waiter.native_handle(), SIGUSR1);
    waiter.join();
    return rc;
  } catch (const std::exception& e) {
    LogLine() << "paxsense-agent: " << e.what();
    return 1;
  }
}
