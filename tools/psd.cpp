// paxsense psd: Welch PSD (Hann, 50 % overlap, mean removed, density) of one axis of a log.
#include <cstdio>
#include <iostream>

#include "common/dsp/welch.hpp"
#include "tools/cli.hpp"

namespace paxsense::cli {

int run_psd(int argc, char** argv) {
  Flags f("paxsense psd [--fs HZ] [--nperseg N] [--axis x|y|z] [FILE|-]",
          "Welch PSD of one accelerometer axis of a CSV log, in (m/s^2)^2/Hz, equal to\n"
          "scipy.signal.welch(x, fs, window='hann', nperseg=N, noverlap=N//2, detrend='constant').");
  f.value("fs", "HZ", "sample rate (default: from the time column)")
      .value("nperseg", "N", "segment length", "1024")
      .value("axis", "x|y|z", "accelerometer axis", "z");
  if (!parse_or_help(f, argc, argv)) return 0;
  const auto samples = read_log(input_path(f));
  double fs = 0;
  long n = 0;
  try {
    fs = f.has("fs") ? f.number("fs", 0) : estimate_fs(samples);
    n = f.integer("nperseg", 1024);
  } catch (const FlagError& e) {
    throw UsageError(e.what());
  }
  if (!(fs > 0)) throw UsageError("--fs must be > 0");
  if (n < 2 || n > (1 << 22)) throw UsageError("--nperseg must be 2-4194304");
  const std::string axis = f.get("axis");
  const int ax = axis == "x" ? 0 : axis == "y" ? 1 : axis == "z" ? 2 : -1;
  if (ax < 0) throw UsageError("--axis must be x, y or z");
  if (samples.size() < static_cast<std::size_t>(n))
    throw UsageError("log has " + std::to_string(samples.size()) + " samples, fewer than one segment (" + std::to_string(n) + ")");
  dsp::WelchAccumulator w({fs, static_cast<std::size_t>(n), -1});
  std::vector<double> x(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) x[i] = samples[i].accel_g[ax] * kStandardGravity;
  w.push(x.data(), x.size());
  const auto p = w.psd();
  const auto fr = w.frequencies();
  std::printf("frequency_hz,psd\n");
  for (std::size_t k = 0; k < p.size(); ++k) std::printf("%.10g,%.10g\n", fr[k], p[k]);
  return 0;
}

}  // namespace paxsense::cli
