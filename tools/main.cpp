// paxsense: the analysis CLI. A thin dispatcher; each subcommand lives in its own file.
#include <cstring>
#include <iostream>

#include "tools/cli.hpp"
#include "common/util/version.hpp"

namespace {
struct Sub {
  const char* name;
  int (*run)(int, char**);
  const char* help;
};
const Sub kSubs[] = {
    {"simulate", paxsense::cli::run_simulate, "simulate one ride or a line and write the CSV log"},
    {"psd", paxsense::cli::run_psd, "Welch PSD of one axis of a log, CSV frequency_hz,psd"},
    {"rides", paxsense::cli::run_rides, "detect the rides in a log, CSV start_s,end_s,duration_s,rms_mps2"},
    {"summarize", paxsense::cli::run_summarize, "one PSD summary per ride, JSON lines (and --binary wire form)"},
    {"modes", paxsense::cli::run_modes, "modes of the half-car model, CSV mode,frequency_hz,damping_ratio"},
    {"model", paxsense::cli::run_model, "model responses: two-dof transfer function or half-car acceleration PSD"},
    {"estimate", paxsense::cli::run_estimate, "passengers per ride of a log, JSON, with a 95 % interval"},
    {"calibrate", paxsense::cli::run_calibrate, "fit a car's calibration from labelled rides"},
    {"figures", paxsense::cli::run_figures, "SVG figures of the models (transfer functions, PSDs, modes)"},
};

void usage(std::ostream& o) {
  o << "usage: paxsense <command> [options]   (paxsense <command> --help for its options; paxsense --version)\n\ncommands:\n";
  for (const auto& s : kSubs) o << "  " << s.name << std::string(12 - std::strlen(s.name), ' ') << s.help << "\n";
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(std::cerr);
    return 2;
  }
  if (!std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "help")) {
    usage(std::cout);
    return 0;
  }
  if (!std::strcmp(argv[1], "--version")) {
    std::cout << "paxsense " << paxsense::kVersion << "\n";
    return 0;
  }
  for (const auto& s : kSubs) {
    if (std::strcmp(argv[1], s.name) != 0) continue;
    try {
      return s.run(argc - 1, argv + 1);
    } catch (const paxsense::cli::UsageError& e) {
      std::cerr << "paxsense " << s.name << ": " << e.what() << "\n";
      return 2;
    } catch (const std::exception& e) {
      std::cerr << "paxsense " << s.name << ": " << e.what() << "\n";
      return 1;
    }
  }
  std::cerr << "paxsense: unknown command '" << argv[1] << "'\n";
  usage(std::cerr);
  return 2;
}
