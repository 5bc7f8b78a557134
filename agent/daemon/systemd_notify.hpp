#pragma once
// The agent's side of a systemd Type=notify service, through sd_notify(3) from libsystemd:
// READY=1 once the agent runs, STATUS= lines, WATCHDOG=1 pings, STOPPING=1 on the way out.
// Every call is a no-op when the agent was not started by systemd (NOTIFY_SOCKET unset).

#include <string>

namespace paxsense::agent {

void notify_ready(const std::string& status);
void notify_status(const std::string& status);
void notify_watchdog();
void notify_stopping();
// WatchdogSec of the unit in seconds (WATCHDOG_USEC for this process), or 0 when there is none.
double watchdog_interval_s();

}  // namespace paxsense::agent
