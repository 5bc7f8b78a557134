#pragma once
// The server process as Prometheus' process collectors describe one (Linux, from /proc/self):
// CPU time, memory, file descriptors and start time, for GET /metrics. A value the system does
// not give is left out.

#include <string>

namespace paxsense::server {

// The exposition lines (HELP, TYPE and sample) of process_cpu_seconds_total,
// process_resident_memory_bytes, process_virtual_memory_bytes, process_open_fds,
// process_max_fds and process_start_time_seconds.
std::string process_metrics();

}  // namespace paxsense::server
