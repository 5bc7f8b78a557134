#pragma once
// The program's side of a systemd Type=notify service, through sd_notify(3) from libsystemd:
// READY=1 once it serves, STATUS= lines, WATCHDOG=1 pings, RELOADING=1 while it reloads,
// STOPPING=1 on the way out. Shared by the agent and the server. Every call is a no-op when the
// program was not started by systemd (NOTIFY_SOCKET unset).

#include <string>

namespace paxsense::daemon {

void notify_ready(const std::string& status);
void notify_status(const std::string& status);
void notify_watchdog();
void notify_reloading();
void notify_stopping();
// WatchdogSec of the unit in seconds (WATCHDOG_USEC for this process), or 0 when there is none.
double watchdog_interval_s();

}  // namespace paxsense::daemon
