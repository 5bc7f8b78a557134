#pragma once
// Shared plumbing of the paxsense CLI subcommands: each is `int run_X(int argc, char** argv)`
// (argv[0] is the subcommand), prints CSV or JSON to stdout, and reports bad input by throwing
// UsageError (exit 2, one line on stderr).

#include <stdexcept>
#include <string>
#include <vector>

#include "common/io/imu_sample.hpp"
#include "common/util/flags.hpp"

namespace paxsense::cli {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Parses flags; returns false after printing help for --help.
bool parse_or_help(Flags& f, int argc, char** argv);
// The single positional FILE (or "-" for stdin, the default).
std::string input_path(const Flags& f);
// Reads a CSV log (UsageError on bad input).
std::vector<ImuSample> read_log(const std::string& path);
// Sample rate from the median time step.
double estimate_fs(const std::vector<ImuSample>& s);
// --service-accel M/S2 (declares it on f): the fleet's traction and braking rate, which a ride
// too short for a cruise spectrum is modelled with (EstimatorOptions::ramp_accel_mps2).
void add_service_accel_flag(Flags& f);
// Its value after parsing, checked (0.3-2.0; UsageError otherwise).
double service_accel(const Flags& f);

int run_simulate(int argc, char** argv);
int run_psd(int argc, char** argv);
int run_rides(int argc, char** argv);
int run_summarize(int argc, char** argv);
int run_modes(int argc, char** argv);
int run_model(int argc, char** argv);
int run_estimate(int argc, char** argv);
int run_figures(int argc, char** argv);
int run_calibrate(int argc, char** argv);

}  // namespace paxsense::cli
