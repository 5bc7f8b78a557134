#pragma once
// Clock helpers. UTC times are carried as milliseconds since the Unix epoch (int64).

#include <cstdint>
#include <optional>
#include <string>

namespace paxsense {

// Current UTC time in ms (CLOCK_REALTIME).
std::int64_t utc_now_ms();
// Monotonic time in seconds (CLOCK_MONOTONIC), for intervals and sampling.
double monotonic_s();
// CPU time the calling thread has used, in seconds (CLOCK_THREAD_CPUTIME_ID): what a piece of
// work cost, without the time its thread waited for a core.
double thread_cpu_s();
// "2026-12-13T01:53:52.123Z".
std::string format_iso8601_ms(std::int64_t utc_ms);
// Parses "YYYY-MM-DDTHH:MM:SS[.fff]Z" (or a plain integer of ms). nullopt when malformed.
std::optional<std::int64_t> parse_iso8601_ms(const std::string& s);
// HTTP dates (RFC 9110 IMF-fixdate): "Sun, 06 Nov 1994 08:49:37 GMT", whole seconds.
std::string format_http_date(std::int64_t utc_ms);
// nullopt when not an IMF-fixdate (the obsolete forms are not accepted).
std::optional<std::int64_t> parse_http_date(const std::string& s);

}  // namespace paxsense
