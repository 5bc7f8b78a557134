// The paxsense CLI as a user runs it: outputs and the exit code 2 on bad input.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <nlohmann/json.hpp>

#include "common/util/version.hpp"
#include "integration/process.hpp"
#include "test_paths.hpp"

using namespace paxsense::testing;

namespace {
// The CLI run once: exit code, standard output and standard error (err empty unless split: then
// out holds standard output alone, else both).
struct SplitResult {
  int rc;
  std::string out, err;
};
SplitResult run_cli(std::vector<std::string> args, bool split) {
  static int n = 0;
  const auto base = std::filesystem::temp_directory_path() / ("paxsense-cli-" + std::to_string(::getpid()) + "-" + std::to_string(n++));
  const std::string log = base.string() + ".log", err = split ? base.string() + ".err" : std::string();
  args.insert(args.begin(), PAXSENSE_CLI_BIN);
  Process p(args, log, err);
  const auto rc = p.wait(120);
  REQUIRE(rc);
  SplitResult r{*rc, p.log(), {}};
  if (split) {
    std::ifstream e(err);
    std::stringstream es;
    es << e.rdbuf();
    r.err = es.str();
    std::filesystem::remove(err);
  }
  std::filesystem::remove(log);
  return r;
}
struct Result {
  int rc;
  std::string out;  // standard output and standard error together
};
Result run(std::vector<std::string> args) {
  auto r = run_cli(std::move(args), false);
  return {r.rc, std::move(r.out)};
}
// run() with standard error apart from standard output.
SplitResult run_split(std::vector<std::string> args) { return run_cli(std::move(args), true); }
std::string tmp(const std::string& name) { return (std::filesystem::temp_directory_path() / ("paxsense-cli-" + std::to_string(::getpid()) + "-" + name)).string(); }
void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
}
}  // namespace

TEST_CASE("CLI: simulate, rides, psd and summarize agree on one ride", "[cli]") {
  const std::string csv = tmp("ride.csv"), truth = tmp("truth.json");
  auto r = run({"simulate", "--passengers", "40", "--speed-kmh", "50", "--length-m", "1200", "--out", csv, "--truth", truth});
  REQUIRE(r.rc == 0);
  r = run({"rides", csv});
  REQUIRE(r.rc == 0);
  CHECK(r.out.rfind("start_s,end_s,duration_s,rms_mps2\n", 0) == 0);
  CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 2);  // header + one ride
  r = run({"psd", "--nperseg", "512", csv});
  REQUIRE(r.rc == 0);
  CHECK(r.out.rfind("frequency_hz,psd\n", 0) == 0);
  CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 1 + 257);
  r = run({"summarize", csv, "--binary", tmp("ride.bin")});
  REQUIRE(r.rc == 0);
  CHECK(r.out.find("\"final\":true") != std::string::npos);
  CHECK(std::filesystem::file_size(tmp("ride.bin")) > 300);
  for (auto f : {csv, truth, tmp("ride.bin")}) std::filesystem::remove(f);
}

TEST_CASE("CLI: modes and model", "[cli]") {
  auto r = run({"modes", "--passengers", "0"});
  REQUIRE(r.rc == 0);
  CHECK(r.out.find("carbody bending 1,12.") != std::string::npos);
  r = run({"model", "--kind", "two-dof", "--passengers", "100", "--freqs", "0.5,1,2"});
  REQUIRE(r.rc == 0);
  CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 4);
  r = run({"model", "--kind", "half-car", "--passengers", "100", "--position-m", "0", "--speed-kmh", "60", "--track-class", "4", "--freqs", "1,10"});
  REQUIRE(r.rc == 0);
  CHECK(r.out.rfind("frequency_hz,accel_psd\n", 0) == 0);
}

TEST_CASE("CLI: figures writes labelled SVG plots", "[cli]") {
  const std::string dir = tmp("figs");
  auto r = run({"figures", "--out", dir});
  REQUIRE(r.rc == 0);
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    std::ifstream f(e.path());
    std::stringstream ss;
    ss << f.rdbuf();
    CHECK(ss.str().rfind("<svg", 0) == 0);
    const bool labelled = ss.str().find("frequency") != std::string::npos || ss.str().find("passengers") != std::string::npos;
    CHECK(labelled);  // axis label with its unit
    CHECK(ss.str().find("<polyline") != std::string::npos);
    ++files;
  }
  CHECK(files == 7);
  std::filesystem::remove_all(dir);
  CHECK(run({"figures"}).rc == 2);
}

TEST_CASE("CLI: estimate reports each ride of a log", "[cli]") {
  const std::string csv = tmp("est.csv");
  REQUIRE(run({"simulate", "--passengers", "120", "--speed-kmh", "50", "--length-m", "2000", "--out", csv}).rc == 0);
  auto r = run({"estimate", csv});
  REQUIRE(r.rc == 0);
  CHECK(r.out.find("\"occupancy_status\"") != std::string::npos);
  CHECK(r.out.find("\"passengers_low\"") != std::string::npos);
  const auto j = nlohmann::json::parse(r.out);
  REQUIRE(!j.at("rides").empty());
  for (const auto& ride : j.at("rides")) {
    CHECK(ride.at("variance_inflation").get<double>() > 0.5);
    CHECK(ride.at("variance_inflation").get<double>() < 4);
    CHECK(ride.at("calibration_sd").get<double>() == 0);  // no calibration
  }
  std::filesystem::remove(csv);
}

TEST_CASE("CLI: estimate flags a ride the model does not explain", "[cli]") {
  // A log from a sensor above the bogie, estimated as if the sensor were at the centre (the
  // default --position-m): the model of a centre mount fits it poorly, and the CLI says so.
  const std::string csv = tmp("bogie.csv");
  REQUIRE(run({"simulate", "--passengers", "150", "--speed-kmh", "60", "--length-m", "2000", "--position", "bogie", "--out", csv}).rc == 0);
  const auto wrong = run_split({"estimate", csv});
  REQUIRE(wrong.rc == 0);
  const auto right = run_split({"estimate", "--position-m", "8.75", csv});
  REQUIRE(right.rc == 0);
  const auto jw = nlohmann::json::parse(wrong.out), jr = nlohmann::json::parse(right.out);
  REQUIRE(jw.at("rides").size() == 1);
  REQUIRE(jr.at("rides").size() == 1);
  const auto &w = jw.at("rides")[0], &r = jr.at("rides")[0];
  INFO("told centre: " << w.dump() << "\nat the bogie: " << r.dump() << "\nstderr: " << wrong.err);
  CHECK(w.at("poor_fit").get<bool>());
  CHECK(w.at("deviance_per_bin").get<double>() > 5);
  CHECK(wrong.err.find("fits the model poorly") != std::string::npos);
  CHECK(wrong.err.find("--position-m") != std::string::npos);
  CHECK_FALSE(r.at("poor_fit").get<bool>());
  CHECK(r.at("deviance_per_bin").get<double>() < 2);
  CHECK(right.err.find("poorly") == std::string::npos);
  CHECK(std::fabs(r.at("passengers").get<double>() - 150) <= 10);
  std::filesystem::remove(csv);
}

TEST_CASE("CLI: calibrate writes a calibration that estimate accepts; bad labels are refused", "[cli]") {
  const std::string dir = tmp("cal");
  std::filesystem::create_directories(dir);
  int i = 0;
  {
    std::ofstream labels(dir + "/labels.csv");
    labels << "file,passengers\n";
    for (int n : {0, 120}) {
      const std::string f = dir + "/r" + std::to_string(i) + ".csv";
      REQUIRE(run({"simulate", "--passengers", std::to_string(n), "--speed-kmh", std::to_string(45 + 15 * i), "--length-m", "1500",
                   "--segment-seed", std::to_string(i + 3), "--out", f}).rc == 0);
      labels << "r" << i++ << ".csv," << n << "\n";
    }
  }
  auto r = run({"calibrate", "--labels", dir + "/labels.csv", "--out", dir + "/cal.json"});
  INFO(r.out);
  REQUIRE(r.rc == 0);
  CHECK(std::filesystem::exists(dir + "/cal.json"));
  r = run({"estimate", "--calibration", dir + "/cal.json", dir + "/r1.csv"});
  REQUIRE(r.rc == 0);
  CHECK(nlohmann::json::parse(r.out).at("rides").at(0).at("calibration_sd").get<double>() > 0);  // two rides leave it uncertain
  CHECK(run({"estimate", "--car-class", "metro-zhou2009-air", "--calibration", dir + "/cal.json", dir + "/r1.csv"}).rc == 2);
  write_text(dir + "/bad.csv", "file,passengers\nmissing.csv,10\nr0.csv,0\n");
  r = run({"calibrate", "--labels", dir + "/bad.csv", "--out", dir + "/x.json"});
  CHECK(r.rc == 2);
  CHECK(r.out.find("no such file") != std::string::npos);
  write_text(dir + "/one.csv", "file,passengers\nr0.csv,0\n");
  CHECK(run({"calibrate", "--labels", dir + "/one.csv", "--out", dir + "/x.json"}).rc == 2);
  // --segment without a calibration, or one the calibration has not learned: refused.
  r = run({"estimate", "--segment", "A-B", dir + "/r1.csv"});
  CHECK(r.rc == 2);
  CHECK(r.out.find("--segment needs --calibration") != std::string::npos);
  r = run({"estimate", "--calibration", dir + "/cal.json", "--segment", "A-B", dir + "/r1.csv"});
  CHECK(r.rc == 2);
  CHECK(r.out.find("segment 'A-B' is not in the calibration") != std::string::npos);
  // Labels with a segment column: the calibration learns the segment; estimate uses it.
  write_text(dir + "/seg.csv", "file,passengers,segment\nr0.csv,0,A-B\nr1.csv,120,C-D\n");
  r = run({"calibrate", "--labels", dir + "/seg.csv", "--out", dir + "/seg.json"});
  INFO(r.out);
  REQUIRE(r.rc == 0);
  CHECK(r.out.find("\"A-B\"") != std::string::npos);
  r = run({"estimate", "--calibration", dir + "/seg.json", "--segment", "C-D", dir + "/r1.csv"});
  CHECK(r.rc == 0);
  CHECK(r.out.find("\"segment\": \"C-D\"") != std::string::npos);
  write_text(dir + "/badhdr.csv", "file,passengers,track\nr0.csv,0,x\n");
  r = run({"calibrate", "--labels", dir + "/badhdr.csv", "--out", dir + "/x.json"});
  CHECK(r.rc == 2);
  CHECK(r.out.find("header must be") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("CLI: estimate and calibrate take the fleet's service acceleration", "[cli]") {
  // Two short rides (whole-ride spectra) of a line braking and accelerating at 0.8 m/s².
  const std::string line = tmp("line08.json"), csv = tmp("line08.csv");
  write_text(line, R"({"dwell_s": 20, "accel_mps2": 0.8, "segments": [
    {"length_m": 520, "track_class": 4, "segment_seed": 3, "cruise_kmh": 72, "passengers": 160},
    {"length_m": 520, "track_class": 4, "segment_seed": 4, "cruise_kmh": 76, "passengers": 220}]})");
  REQUIRE(run({"simulate", "--line", line, "--out", csv}).rc == 0);
  const auto assumed = run({"estimate", csv}), fleet = run({"estimate", "--service-accel", "0.8", csv});
  REQUIRE(assumed.rc == 0);
  REQUIRE(fleet.rc == 0);
  const auto a = nlohmann::json::parse(assumed.out).at("rides"), b = nlohmann::json::parse(fleet.out).at("rides");
  REQUIRE(a.size() == 2);
  REQUIRE(b.size() == 2);
  INFO("1.0 m/s2: " << a.dump() << "\n0.8 m/s2: " << b.dump());
  for (std::size_t i = 0; i < 2; ++i) {
    CHECK_FALSE(b[i].at("cruise_only").get<bool>());
    // The ramps at 0.8 m/s² reach about 71 and 73 km/h in 520 m.
    CHECK(b[i].at("speed_kmh").get<double>() < 75);
    CHECK(a[i].at("passengers").get<double>() != b[i].at("passengers").get<double>());
  }
  for (const auto& args : {std::vector<std::string>{"estimate", "--service-accel", "5", csv},
                           std::vector<std::string>{"calibrate", "--service-accel", "0.1", "--labels", line, "--out", tmp("x.json")}}) {
    auto r = run(args);
    INFO(args[0] << ": " << r.out);
    CHECK(r.rc == 2);
    CHECK(r.out.find("--service-accel must be 0.3-2.0") != std::string::npos);
  }
  std::filesystem::remove(line);
  std::filesystem::remove(csv);
}

TEST_CASE("CLI: bad input exits 2 with one line", "[cli]") {
  const std::string bad = tmp("bad.csv");
  for (const std::string& text : {std::string(""), std::string("a,b,c\n1,2,3\n"), std::string("time_s,accel_x_g,accel_y_g,accel_z_g\n0,0,0,x\n"),
                                   std::string("time_s,accel_x_g,accel_y_g,accel_z_g\n1,0,0,1\n0.5,0,0,1\n")}) {
    write_text(bad, text);
    for (const char* cmd : {"psd", "rides", "summarize", "estimate"}) {
      auto r = run({cmd, bad});
      INFO(cmd << " on '" << text << "': " << r.out);
      CHECK(r.rc == 2);
      CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 1);
    }
  }
  CHECK(run({"psd", "/nonexistent/file.csv"}).rc == 2);
  CHECK(run({"modes", "--passengers", "-3"}).rc == 2);
  CHECK(run({"model", "--kind", "three-dof", "--freqs", "1"}).rc == 2);
  CHECK(run({"simulate", "--track-class", "9", "--out", tmp("x.csv")}).rc == 2);
  CHECK(run({"nonsense"}).rc == 2);
  CHECK(run({"psd", "--help"}).rc == 0);
  const auto version = run({"--version"});
  CHECK(version.rc == 0);
  CHECK(version.out == std::string("paxsense ") + paxsense::kVersion + "\n");
  std::filesystem::remove(bad);
}
