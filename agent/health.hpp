#pragma once
// The agent's health as it travels with every upload batch (X-Paxsense-* headers): sensor
// status, samples the sensor lost, and the CPU temperature (from the kernel's thermal zone;
// absent where there is none). Version, uptime, spool depth, drops and the clock come from the
// uploader.

#include <cstdint>
#include <optional>
#include <string>

namespace paxsense::agent {

struct Health {
  std::string sensor_status = "starting";  // "ok", "no samples for N s", "failed: …", "ended"
  std::uint64_t dropped_samples = 0;
  std::optional<double> cpu_temp_c;
};

// Whether the kernel holds the wall clock as synchronised (NTP, systemd-timesyncd, chrony: they
// clear its STA_UNSYNC flag, and ntp_adjtime then stops answering TIME_ERROR); nullopt when the
// kernel cannot be asked. A Raspberry Pi without a real-time clock runs unsynchronised, on
// fake-hwclock's saved time, until the network's time arrives.
std::optional<bool> wall_clock_synchronized();

// °C from a thermal-zone file holding millidegrees ("48312\n"); nullopt when unreadable.
std::optional<double> read_cpu_temp_c(const std::string& path = "/sys/class/thermal/thermal_zone0/temp");

}  // namespace paxsense::agent
