// paxsense-agent: parse flags, load the config, run until drained or SIGINT/SIGTERM.
#include <pthread.h>
#include <signal.h>

#include <iostream>
#include <thread>

#include "agent/agent.hpp"
#include "agent/config.hpp"
#include "common/util/flags.hpp"

int main(int argc, char** argv) {
  using namespace paxsense;
  Flags f("paxsense-agent [--config FILE] [options]",
          "The paxsense car agent: samples the IMU, summarises each ride's vibration as a PSD, keeps the summaries\n"
          "in a durable spool and uploads them to the fleet server over HTTPS.");
  f.value("config", "FILE", "agent configuration (JSON)", "/etc/paxsense/agent.json")
      .toggle("check-config", "validate the configuration, print a one-line verdict and exit")
      .toggle("exit-when-drained", "with a replay or finite simulator source: exit 0 once all is uploaded")
      .toggle("help", "show this help");
  try {
    f.parse(argc, argv);
  } catch (const FlagError& e) {
    std::cerr << "paxsense-agent: " << e.what() << "\n";
    return 2;
  }
  if (f.has("help")) {
    std::cout << f.help_text();
    return 0;
  }
  agent::AgentConfig cfg;
  try {
    cfg = agent::load_agent_config(f.get("config"));
  } catch (const std::exception& e) {
    std::cerr << "paxsense-agent: " << e.what() << "\n";
    return 2;
  }
  if (f.has("check-config")) {
    std::cout << "config ok: car " << cfg.car_id << ", device " << cfg.device_id << ", source " << cfg.source.type << "\n";
    return 0;
  }
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGUSR1);  // internal: wakes the signal thread at exit
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  signal(SIGPIPE, SIG_IGN);
  try {
    agent::AgentOptions opt;
    opt.exit_when_drained = f.has("exit-when-drained");
    agent::Agent a(cfg, opt);
    std::thread waiter([&] {
      int sig = 0;
      sigwait(&set, &sig);
      if (sig == SIGUSR1) return;
      std::cerr << "paxsense-agent: signal " << sig << ", flushing and stopping\n";
      a.stop();
    });
    const int rc = a.run();
    pthread_kill(waiter.native_handle(), SIGUSR1);
    waiter.join();
    return rc;
  } catch (const std::exception& e) {
    std::cerr << "paxsense-agent: " << e.what() << "\n";
    return 1;
  }
}
