#include "accuracy/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

namespace paxsense::bench {

namespace {
struct Stats {
  int count = 0, covered = 0;
  double abs = 0, sum = 0, sq = 0, abs_full = 0, abs_exact = 0, crb2 = 0, sb2 = 0, cbm2 = 0;
  void add(const Row& r) {
    const double e = r.est - r.n;
    ++count;
    abs += std::fabs(e);
    sum += e;
    sq += e * e;
    abs_full += std::fabs(r.est_full - r.n);
    abs_exact += std::fabs(r.est_exact - r.n);
    crb2 += r.crb_sd * r.crb_sd;
    sb2 += r.sb_sd * r.sb_sd;
    cbm2 += r.cbm_sd * r.cbm_sd;
    covered += (r.lo <= r.n && r.n <= r.hi);
  }
};

// The targets for one row, "ok" or each miss by name: RMSE within 1.5 x the CRB, 95 %
// intervals covering 90-98 % of rides, compression costing <= 0.3 passengers of MAE, and (for the
// target condition) MAE <= 3.
std::string target_misses(double mae, double ratio, double cover, double dmae_q, bool mae_target) {
  std::string m;
  auto miss = [&](const std::string& what) { m += (m.empty() ? "MISS " : ", ") + what; };
  if (mae_target && mae > 3) miss("MAE > 3");
  if (ratio > 1.5) miss("RMSE/CRB > 1.5");
  if (cover < 90 || cover > 98) miss(cover < 90 ? "cover95 < 90%" : "cover95 > 98%");
  if (dmae_q > 0.3) miss("dMAE_q > 0.3");
  return m.empty() ? "ok" : m;
}

void print_group(const char* title, const std::map<std::string, Stats>& g, bool mae_target = false) {
  std::printf("\n%s\n%-22s %5s %7s %7s %7s %7s %9s %8s %9s %9s %8s %8s  %s\n", title, "condition", "rides", "MAE", "bias", "RMSE", "CRB", "RMSE/CRB",
              "RMSE/SB", "RMSE/CBm", "cover95", "dMAE_q", "dMAE_s", "targets");
  for (const auto& [name, s] : g) {
    if (!s.count) continue;
    const double rmse = std::sqrt(s.sq / s.count), crb = std::sqrt(s.crb2 / s.count), sb = std::sqrt(s.sb2 / s.count), cbm = std::sqrt(s.cbm2 / s.count);
    const double mae = s.abs / s.count, cover = 100.0 * s.covered / s.count, dq = (s.abs - s.abs_full) / s.count;
    std::printf("%-22s %5d %7.2f %+7.2f %7.2f %7.2f %9.2f %8.2f %9.2f %8.1f%% %+8.2f %+8.2f  %s\n", name.c_str(), s.count, mae, s.sum / s.count, rmse,
                crb, rmse / crb, rmse / sb, rmse / cbm, cover, dq, (s.abs - s.abs_exact) / s.count,
                target_misses(mae, rmse / crb, cover, dq, mae_target).c_str());
  }
}

// Every ride of a table as one CSV line, when PAXSENSE_ACCURACY_ROWS names a file (for analyses
// beyond the tables: each ride's error against its own bounds, by any condition).
void write_rows(const char* heading, const std::vector<Row>& rows) {
  const char* path = std::getenv("PAXSENSE_ACCURACY_ROWS");
  if (!path || !*path) return;
  static bool started = false;
  std::FILE* f = std::fopen(path, started ? "a" : "w");
  if (!f) {
    std::fprintf(stderr, "estimator_accuracy: cannot write %s\n", path);
    return;
  }
  if (!started)
    std::fprintf(f, "table,truth,kmh,length_m,track_class,sensor_x_m,air,cruise_s,n_avg,est,low,high,est_full,est_exact,speed_est_kmh,"
                    "crb_sd,sb_sd,cb_sd,cbm_sd,sbm_sd,cruise_only,deviance_per_bin\n");
  started = true;
  for (const auto& r : rows)
    std::fprintf(f, "\"%s\",%d,%.3f,%.0f,%d,%.2f,%d,%.1f,%u,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%.3f\n", heading, r.n, r.kmh, r.length,
                 r.track, r.x, r.air ? 1 : 0, r.cruise_s, r.k, r.est, r.lo, r.hi, r.est_full, r.est_exact, r.speed_est, r.crb_sd, r.sb_sd, r.cb_sd,
                 r.cbm_sd, r.sbm_sd, r.cruise_only ? 1 : 0, r.deviance_per_bin);
  std::fclose(f);
}

}  // namespace

void report(const char* heading, const std::vector<Row>& rows) {
  write_rows(heading, rows);
  for (const auto& r : rows)
    if (std::fabs(r.est - r.n) > 10)
      std::printf("large error: truth %d est %.1f [%.1f, %.1f] (exact search %.1f) speed %.1f/%.1f km/h class %d length %.0f cruise %.0f s K %u x %.2f %s\n"
                  "  again (as its class): estimator_accuracy ride %s %d %.17g %.0f %d %.2f %llu %llu\n",
                  r.n, r.est, r.lo, r.hi, r.est_exact, r.speed_est, r.kmh, r.track, r.length, r.cruise_s, r.k, r.x, r.air ? "air" : "steel",
                  r.air ? "metro-zhou2009-air" : "metro-zhou2009", r.n, r.kmh, r.length, r.track, r.x, static_cast<unsigned long long>(r.track_seed),
                  static_cast<unsigned long long>(r.sim_seed));
  for (const auto& r : rows)
    if (std::fabs(r.est - r.n) > 10 && r.calibrated)
      std::printf("  again (the calibrated car, truth %d est %.1f): estimator_accuracy ride %s %d %.17g %.0f %d %.2f %llu %llu %.17g %.17g %.17g %.17g %.17g "
                  "%.17g %.17g\n",
                  r.n, r.est, r.air ? "metro-zhou2009-air" : "metro-zhou2009", r.n, r.kmh, r.length, r.track, r.x,
                  static_cast<unsigned long long>(r.track_seed), static_cast<unsigned long long>(r.sim_seed), r.true_dm, r.true_es,
                  r.cal.carbody_mass_offset_kg, r.cal.bending_stiffness_scale, r.cal.mass_offset_sd_kg, r.cal.log_stiffness_sd,
                  r.cal.mass_stiffness_correlation);
  std::map<std::string, Stats> all, pos, spring, track, cruise, spectrum, centre_long, speed;
  for (const auto& r : rows) {
    all["all rides"].add(r);
    pos[r.x == 0 ? "centre" : "above bogie"].add(r);
    spring[r.air ? "air springs" : "steel springs"].add(r);
    track["FRA class " + std::to_string(r.track)].add(r);
    cruise[r.cruise_s >= 60 ? "cruise >= 60 s" : "cruise < 60 s"].add(r);
    spectrum[r.cruise_only ? "cruise spectrum" : "whole-ride spectrum"].add(r);
    speed[r.kmh < 50 ? "30-50 km/h" : r.kmh < 70 ? "50-70 km/h" : "70-90 km/h"].add(r);
    if (r.x == 0 && r.cruise_s >= 60) centre_long["centre, cruise >= 60 s"].add(r);
  }
  std::printf("\n=== %s: %zu rides ===\n", heading, rows.size());
  std::printf("MAE/bias/RMSE in passengers, from decoded wire summaries; CRB = rms Cramer-Rao sd of n (true car model);\n"
              "SB = the sd the Whittle fit can reach from a Welch PSD (CRB x sqrt(F), F from the correlation of neighbouring bins);\n"
              "CBm = the Cramer-Rao sd with the bins' covariance of the model's own spectrum (its wheel-delay comb included);\n"
              "cover95 = rides whose 95%% interval holds the truth; dMAE_q = MAE(decoded) - MAE(full precision);\n"
              "dMAE_s = MAE(table search, shipped) - MAE(exact search, reference);\n"
              "targets = ok, or each target the row misses (RMSE/CRB <= 1.5, cover95 in 90-98%%, dMAE_q <= 0.3; MAE <= 3 in the target condition)\n");
  print_group("Overall", all);
  print_group("Target condition (MAE <= 3)", centre_long, true);
  print_group("By sensor position", pos);
  print_group("By secondary suspension", spring);
  print_group("By track class", track);
  print_group("By cruise length", cruise);
  print_group("By spectrum (whole ride: the cruise too short for its own)", spectrum);
  print_group("By speed", speed);
  int speed_ok = 0;
  for (const auto& r : rows) speed_ok += std::fabs(r.speed_est - r.kmh) < 1.0;
  std::printf("\nspeed found within 1 km/h in %d of %zu rides\n", speed_ok, rows.size());
  // The bound with the bins' correlation (bounds.hpp): what the 1.5 x CRB target asks against what
  // any estimator from these summaries can reach.
  if (!rows.empty()) {
    double cb2 = 0, cbm2 = 0, cbm2_counted = 0, sbm2 = 0, crb2 = 0, sq = 0, lo = 1e9, hi = 0, z2 = 0, tail2 = 0;
    int tail = 0;
    for (const auto& r : rows) {
      const double e = r.est - r.n;
      cb2 += r.cb_sd * r.cb_sd, cbm2 += r.cbm_sd * r.cbm_sd, crb2 += r.crb_sd * r.crb_sd, sq += e * e;
      if (!(r.cbm_sd > 0)) continue;  // a ride too short to reach its speed can leave the bounds at 0
      sbm2 += r.sbm_sd * r.sbm_sd, cbm2_counted += r.cbm_sd * r.cbm_sd;
      lo = std::min(lo, r.sb_sd / r.cb_sd), hi = std::max(hi, r.sb_sd / r.cb_sd);
      const double z = e / r.cbm_sd;
      z2 += z * z;
      if (std::fabs(z) > 3) ++tail, tail2 += z * z;
    }
    const double count = static_cast<double>(rows.size());
    const double cb = std::sqrt(cb2 / count), cbm = std::sqrt(cbm2 / count), crb = std::sqrt(crb2 / count), rmse = std::sqrt(sq / count);
    std::printf("CB = the Cramer-Rao sd with the Welch bins' correlation for a smooth spectrum: rms %.2f = %.2f x CRB; RMSE/CB %.2f; "
                "SB/CB per ride %.3f-%.3f\n",
                cb, cb / crb, rmse / cb, lo, hi);
    std::printf("CBm = the same with the covariance of the model's own spectrum (the bins taken as Gaussian with it): "
                "rms %.2f = %.2f x CRB; RMSE/CBm %.2f, so RMSE <= 1.5 x CRB asks for %.3f x CBm; errors beyond 3 CBm: %d rides, %.1f%% of "
                "the squared errors in CBm units\n",
                cbm, cbm / crb, rmse / cbm, 1.5 * crb / cbm, tail, z2 > 0 ? 100 * tail2 / z2 : 0.0);
    std::printf("SBm = the Whittle fit's own asymptotic sd under that covariance (it weighs the bins alike, the bound by the "
                "inverse covariance): rms %.3f x CBm\n",
                cbm2_counted > 0 ? std::sqrt(sbm2 / cbm2_counted) : 0.0);
  }
}

}  // namespace paxsense::bench
