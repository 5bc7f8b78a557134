// paxsense summarize: the agent's pipeline over a log: one PSD summary per ride.
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "common/summary/codec.hpp"
#include "common/summary/ride_summarizer.hpp"
#include "common/util/time.hpp"
#include "tools/cli.hpp"

namespace paxsense::cli {

int run_summarize(int argc, char** argv) {
  Flags f("paxsense summarize [options] [FILE|-] [--binary OUT]",
          "Runs the on-car pipeline (segmenter -> Welch -> summary) over a CSV log and prints one JSON summary per\n"
          "ride per line, as decoded from the wire format. --binary writes the wire-format batch too.");
  f.value("nperseg", "N", "Welch segment length", "1024")
      .value("car-id", "ID", "car id in the summaries", "car")
      .value("device-id", "ID", "device id in the summaries", "cli")
      .value("position-m", "X", "sensor position from the body centre", "0")
      .value("start-utc", "TIME", "UTC time of t = 0 in the log (ISO 8601)", "2026-01-01T00:00:00Z")
      .value("binary", "OUT", "write the wire-format summaries to OUT");
  if (!parse_or_help(f, argc, argv)) return 0;
  const auto samples = read_log(input_path(f));
  SummarizerOptions o;
  try {
    o.fs_hz = estimate_fs(samples);
    o.nperseg = static_cast<std::size_t>(f.integer("nperseg", 1024));
    o.position_m = f.number("position-m", 0);
  } catch (const FlagError& e) {
    throw UsageError(e.what());
  }
  o.car_id = f.get("car-id");
  o.device_id = f.get("device-id");
  if (!valid_id(o.car_id) || !valid_id(o.device_id)) throw UsageError("ids must be 1-32 chars of [A-Za-z0-9._-]");
  const auto epoch = parse_iso8601_ms(f.get("start-utc"));
  if (!epoch) throw UsageError("--start-utc must be ISO 8601 like 2026-01-01T00:00:00Z");
  o.epoch_ms = *epoch;
  std::vector<std::uint8_t> batch;
  std::size_t rides = 0;
  RideSummarizer rs(o, [&](const RideOutput& r) {
    const auto wire = encode_summary(r.summary);
    batch.insert(batch.end(), wire.begin(), wire.end());
    nlohmann::json j = decode_summary(wire);
    j["start_s"] = r.start_s;
    j["end_s"] = r.end_s;
    j["wire_bytes"] = wire.size();
    std::cout << j.dump() << "\n";
    ++rides;
  });
  for (const auto& s : samples) rs.push(s);
  rs.finish();
  if (f.has("binary")) {
    std::ofstream out(f.get("binary"), std::ios::binary);
    if (!out) throw UsageError("cannot write '" + f.get("binary") + "'");
    out.write(reinterpret_cast<const char*>(batch.data()), static_cast<std::streamsize>(batch.size()));
  }
  if (rides == 0) throw UsageError("no ride found in the log");
  return 0;
}

}  // namespace paxsense::cli
