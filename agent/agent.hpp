#pragma once
// The agent daemon: a producer thread runs source → RideSummarizer → spool (a summary exists
// once it is on disk); the upload loop drains the spool to the server with exponential
// backoff and jitter. stop() (from any thread) ends the source, gives the uploader a few
// seconds to flush, and makes run() return.
//
// With exit_when_drained, run() returns 0 once the source has ended and the spool is empty.
// run() returns non-zero when the source fails (unreadable file, bad samples).

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>

#include "agent/config.hpp"
#include "agent/health.hpp"
#include "common/util/version.hpp"

namespace paxsense::agent {

inline constexpr const char* kAgentVersion = kVersion;

struct AgentOptions {
  bool exit_when_drained = false;
  double flush_on_stop_s = 3.0;
};

class Agent {
 public:
  Agent(const AgentConfig& cfg, const AgentOptions& opt);
  ~Agent();
  int run();
  void stop();
  // The sensor's health now (thread-safe): what the watchdog and the upload headers report.
  Health health() const;
  std::string describe() const;  // car, device, source, spool, server in one line

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace paxsense::agent
