// Accuracy of the estimator on simulated rides it has never seen, against the Cramér–Rao bound
// of its own likelihood. Prints tables; asserts nothing. Usage: estimator_accuracy [RIDES=960] [CARS=12] [LABELLED=10] [SEED]
// (960 rides, about 5 minutes: the tables' conditions hold 200-350 rides each. At 240 rides,
// 50-90 per condition, a condition whose intervals cover exactly 95 % shows a coverage outside
// 90-98 % with a probability of 10-30 %, so that in most runs some condition would:
// docs/accuracy.md.)
//
// Environment: PAXSENSE_ACCURACY_ROWS=FILE also writes every ride of both tables to FILE as CSV;
// PAXSENSE_ACCURACY_SPECTRA=gaussian replaces each cruise spectrum's band by the Welch average of
// a Gaussian process with exactly the model's spectrum (below, gaussian_spectrum): the estimator
// on data that differ from its model in nothing but their randomness;
// PAXSENSE_ACCURACY_FLEET_ACCEL=A simulates every ride with traction and braking at A m/s² (the
// simulator's default 1.0 otherwise), and PAXSENSE_ACCURACY_SERVICE_ACCEL=B tells the estimators
// B (EstimatorOptions::ramp_accel_mps2, paxsense-server --service-accel; 1.0 otherwise): a fleet
// that brakes otherwise than the estimator assumes; the bounds stay those of the true ramps;
// PAXSENSE_ACCURACY_MIN_CRUISE_SEGMENTS=N summarises with N (SummarizerOptions::
// min_cruise_segments, 3 otherwise): the shortest cruise that gets a spectrum of its own;
// PAXSENSE_ACCURACY_WIDE_SEARCH_DEVIANCE=D sets EstimatorOptions::wide_search_deviance (3.0
// otherwise; 0: the table search never searches wider); PAXSENSE_ACCURACY_INTERIM=S estimates
// each ride from the ride so far S seconds after it started (its first interim summary), and
// PAXSENSE_ACCURACY_INTERIM_AS_FINAL=1 with it models those as finished rides (the earlier model),
// PAXSENSE_ACCURACY_INTERIM_ONE_MODEL=1 as the ride so far only (EstimatorOptions::
// interim_braking_model false); PAXSENSE_ACCURACY_HINT=1 estimates each ride as the server does
// its uploads: its interim summaries every 20 s in turn, each with the hint of the estimate
// before it (estimate::search_hint), and the final summary with the last one's (the tables are
// the final summaries' as without it; the hints' cost in kernel rows is printed at the end); with
// PAXSENSE_ACCURACY_INTERIM=S (a multiple of 20) the interim summary at S s so, after those before it.
// PAXSENSE_ACCURACY_BEST_MODE=1 reports the best speed mode's load as the estimate
// (EstimatorOptions::average_speed_modes false) instead of the modes' tempered average.
//
// Rides: loads 0–250, cruise 30–90 km/h (not told to the estimator), FRA classes 3–6, lengths
// 600–3000 m, sensor at the centre or above a bogie, steel or air springs, 150 µg/√Hz noise and
// 16-bit quantisation. The car model is the class itself (no calibration step: every simulated
// car is exactly its class). Each ride is estimated twice: from the decoded wire summary (what
// the server sees) and from the full-precision PSD (the cost of compression).
#include <Eigen/Dense>
#include <fftw3.h>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <optional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "common/dsp/fftw_planner.hpp"
#include "common/dsp/welch.hpp"
#include "common/dsp/welch_correlation.hpp"
#include "common/estimate/calibration.hpp"
#include "common/estimate/whittle_inflation.hpp"
#include "common/estimate/estimator.hpp"
#include "common/estimate/model_bank.hpp"
#include "common/estimate/welch_model.hpp"
#include "common/sim/line_simulator.hpp"
#include "common/summary/codec.hpp"
#include "common/summary/ride_summarizer.hpp"

using namespace paxsense;

namespace {
// The environment's settings (above): the simulated fleet's ramps, the estimators' options (the
// ramps they assume), the summariser's shortest cruise spectrum (0: its default).
double g_fleet_accel = 1.0;
estimate::EstimatorOptions g_options;
std::size_t g_min_cruise_segments = 0;
// PAXSENSE_ACCURACY_INTERIM=S: each ride is estimated from its first interim summary, the ride
// so far S seconds after it started (SummarizerOptions::interim_every_s), as the signage shows it
// during the ride, instead of its final summary; the conditions are still the whole ride's.
double g_interim_s = 0;
// PAXSENSE_ACCURACY_INTERIM_AS_FINAL=1 with it: those summaries marked final, so that the
// estimator models them as finished rides (both ramps), as it did before 2026-12-24 (last).
bool g_interim_as_final = false;
// PAXSENSE_ACCURACY_HINT=1: the final summary estimated with the hint its interim summaries'
// estimates give, in turn (SearchHint), as EstimationService does.
bool g_hint = false;
estimate::EstimatorOptions exact_options() {
  estimate::EstimatorOptions o = g_options;
  o.search = estimate::EstimatorOptions::Search::kExact;
  return o;
}
// The bounds' estimator: the true car with the fleet's own ramps.
estimate::EstimatorOptions truth_options() {
  estimate::EstimatorOptions o = g_options;
  o.ramp_accel_mps2 = g_fleet_accel;
  return o;
}

struct Row {
  int n;
  double kmh, length, x, cruise_s;
  int track;
  bool air;
  bool cruise_only;  // the summary's spectrum is of the cruise (else of the whole ride, ramps included)
  double est, lo, hi, est_full, est_exact, crb_sd, sb_sd, cb_sd, cbm_sd, speed_est, sbm_sd;
  double deviance_per_bin;  // Estimate::deviance_per_bin of the estimate from the decoded summary
  std::uint32_t k;
  std::uint64_t track_seed, sim_seed;  // to simulate the ride again
  // A calibrated car's row: the car's true mass offset and stiffness scale, and its calibration.
  bool calibrated;
  double true_dm, true_es;
  estimate::Calibration cal;
};

// The model's PSD at (n, V, level a) with the noise floor, on its bank's fine grid (frequencies into
// *f): the spectrum before the Hann window's smoothing, for the Welch bins' covariance and draws.
std::shared_ptr<const estimate::ModelBank> fine_model_psd(const estimate::Estimator& est, const PsdSummary& s, double n, double v, double a,
                                                         std::vector<double>* f, std::vector<double>* p) {
  auto bank = estimate::get_model_bank(est.car(), estimate::bank_key(est.car(), s, est.options()));  // the estimator's own, cached
  estimate::WelchModel wm(*bank);
  wm.at(n, v);
  const double nd = est.options().noise_ug_per_rthz * 1e-6 * kStandardGravity;
  f->resize(bank->fine_size()), p->resize(bank->fine_size());
  for (std::size_t j = 0; j < f->size(); ++j) (*f)[j] = bank->fine_f(j), (*p)[j] = a * wm.fine()[j] + nd * nd;
  return bank;
}

// Cramér–Rao bound on n from the expected Fisher information of the Whittle likelihood in
// (n, V, ln a): I = K Σ_k ∇E_k ∇E_kᵀ / E_k². Into *sandwich_sd: the sd the Whittle fit itself
// can reach from a Welch average, whose neighbouring bins are correlated — the bound times √F
// (estimate/whittle_inflation.hpp, dsp/welch_correlation.hpp). Into *correlated_sd: the bound
// itself with that correlation, from the information K·Gᵀ C⁻¹ G of the bins taken as Gaussian
// with covariance E_k E_l c_|k−l| / K (G: the gradients of ln E in n, V and ln a; C: the Welch
// bins' correlation), which no unbiased estimator from the summary beats — the Whittle fit
// included, whatever search finds its optimum (to the extent the bins are Gaussian: they are
// χ²-like). Into *model_sd: the same bound with the covariance
// of the model's own spectrum (dsp::hann_welch_covariance_of), whose wheel-delay comb makes
// neighbouring bins correlate otherwise than a smooth spectrum's; for a whole-ride spectrum, the
// covariance of its cruise spectrum (an approximation: the ramps' spectra are smoother). Into
// *whittle_model_sd: the Whittle fit's own asymptotic sd under that covariance, the sandwich
// J⁻¹VJ⁻¹ with J = K·GᵀG and V = K·GᵀMG (M that covariance): what the fit, which weighs every
// bin alike, loses against the bound, which weighs them by M⁻¹.
double crb_sd(const estimate::Estimator& est, const PsdSummary& s, double n, double v, double* sandwich_sd, double* correlated_sd,
              double* model_sd, double* whittle_model_sd) {
  double a = 0;
  est.neg_log_likelihood(s, n, v, &a);
  auto E = [&](double nn, double vv, double la) { return est.model_psd(s, nn, vv, std::exp(la)); };
  const double la = std::log(a);
  const auto e0 = E(n, v, la);
  const double hn = 0.5, hv = v * 1e-4, ha = 1e-3;
  const auto en1 = E(std::max(0.0, n - hn), v, la), en2 = E(n + hn, v, la);
  const double dn = n + hn - std::max(0.0, n - hn);
  const auto ev1 = E(n, v - hv, la), ev2 = E(n, v + hv, la);
  const auto ea1 = E(n, v, la - ha), ea2 = E(n, v, la + ha);
  double I[3][3] = {};
  std::vector<double> gn(e0.size());
  std::vector<std::vector<double>> nuisance(2, std::vector<double>(e0.size()));
  for (std::size_t k = 0; k < e0.size(); ++k) {
    const double g[3] = {(en2[k] - en1[k]) / dn, (ev2[k] - ev1[k]) / (2 * hv), (ea2[k] - ea1[k]) / (2 * ha)};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) I[i][j] += s.n_avg * g[i] * g[j] / (e0[k] * e0[k]);
    gn[k] = g[0] / e0[k], nuisance[0][k] = g[1] / e0[k], nuisance[1][k] = g[2] / e0[k];
  }
  const auto c = dsp::hann_welch_bin_covariance(s.nperseg, s.n_avg);
  const double inflation = estimate::whittle_variance_inflation(gn, nuisance, c);
  {
    const auto nb = static_cast<Eigen::Index>(gn.size());
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(nb, nb), G(nb, 3);
    for (Eigen::Index k = 0; k < nb; ++k) {
      for (std::size_t d = 0; d < c.size() && k + static_cast<Eigen::Index>(d) < nb; ++d)
        C(k, k + static_cast<Eigen::Index>(d)) = C(k + static_cast<Eigen::Index>(d), k) = c[d];
      G(k, 0) = gn[static_cast<std::size_t>(k)], G(k, 1) = nuisance[0][static_cast<std::size_t>(k)], G(k, 2) = nuisance[1][static_cast<std::size_t>(k)];
    }
    const Eigen::Matrix3d info = static_cast<double>(s.n_avg) * (G.transpose() * C.ldlt().solve(G));
    *correlated_sd = std::sqrt(std::max(0.0, info.inverse()(0, 0)));
    std::vector<double> f, p;
    const auto bank = fine_model_psd(est, s, n, v, a, &f, &p);
    const auto cm = dsp::hann_welch_covariance_of(f, p, s.fs_hz, s.nperseg, bank->bin_lo(), static_cast<std::size_t>(nb), s.n_avg);
    const Eigen::Map<const Eigen::MatrixXd> M(cm.matrix.data(), nb, nb);  // symmetric: row- or column-major alike
    const Eigen::Matrix3d info_m = static_cast<double>(s.n_avg) * (G.transpose() * M.ldlt().solve(G));
    *model_sd = std::sqrt(std::max(0.0, info_m.inverse()(0, 0)));
    const Eigen::Matrix3d J = G.transpose() * G, Ji = J.inverse(), V = G.transpose() * M * G;
    *whittle_model_sd = std::sqrt(std::max(0.0, (Ji * V * Ji)(0, 0) / static_cast<double>(s.n_avg)));
  }
  // [I⁻¹]_00 by cofactors.
  const double det = I[0][0] * (I[1][1] * I[2][2] - I[1][2] * I[2][1]) - I[0][1] * (I[1][0] * I[2][2] - I[1][2] * I[2][0]) +
                     I[0][2] * (I[1][0] * I[2][1] - I[1][1] * I[2][0]);
  const double c00 = I[1][1] * I[2][2] - I[1][2] * I[2][1];
  const double sd = std::sqrt(std::max(0.0, c00 / det));
  *sandwich_sd = sd * std::sqrt(inflation);
  return sd;
}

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

// Simulates one ride of `car` (its track and simulator seeds in r) and returns its summary (full precision) and truth, or false when
// the segmenter did not find exactly one ride.
// With interims, the ride's interim summaries too (PAXSENSE_ACCURACY_HINT), simulated every
// kHintInterimS: those before its final summary, or with PAXSENSE_ACCURACY_INTERIM those before
// the one estimated.
constexpr double kHintInterimS = 20;
bool simulate(const CarClass& real, Row& r, PsdSummary* full, double* cruise_mps, std::vector<PsdSummary>* interims = nullptr) {
  sim::Line line;
  line.dwell_s = 15;
  line.accel_mps2 = g_fleet_accel;
  line.segments.push_back({r.length, r.track, r.track_seed, r.kmh, r.n});
  sim::SimOptions o;
  o.sensor_x_m = r.x;
  o.seed = r.sim_seed;
  sim::LineSimulator s(real, line, o);
  const auto& t = s.truth()[0];
  r.cruise_s = t.cruise_end_s - t.cruise_start_s;
  *cruise_mps = t.cruise_mps;
  SummarizerOptions so;
  so.position_m = r.x;
  so.epoch_ms = 1796000000000;
  if (g_min_cruise_segments > 0) so.min_cruise_segments = g_min_cruise_segments;
  so.interim_every_s = interims ? kHintInterimS : g_interim_s;
  std::vector<PsdSummary> out;
  RideSummarizer rs(so, [&](const RideOutput& ro) { out.push_back(ro.summary); });
  ImuSample x;
  while (s.next(&x)) rs.push(x);
  rs.finish();
  const auto finals = std::count_if(out.begin(), out.end(), [](const PsdSummary& p) { return p.final; });
  if (finals != 1) {
    std::printf("ride (%d pax, %.0f km/h, class %d, %.0f m, x %.2f): segmenter found %zu rides, skipped\n", r.n, r.kmh, r.track, r.length, r.x,
                static_cast<std::size_t>(finals));
    return false;
  }
  if (g_interim_s > 0) {  // the ride so far at g_interim_s: its first interim summary (with hints: the one at g_interim_s)
    auto first = std::find_if(out.begin(), out.end(), [](const PsdSummary& p) { return !p.final; });
    if (interims) {
      const auto k = static_cast<std::ptrdiff_t>(std::lround(g_interim_s / kHintInterimS)) - 1;
      first = std::count_if(out.begin(), out.end(), [](const PsdSummary& p) { return !p.final; }) > k ? out.begin() + k : out.end();
      if (first != out.end()) interims->assign(out.begin(), first);
    }
    if (first == out.end()) {
      std::printf("ride (%d pax, %.0f km/h, %.0f m): over before its first interim summary, skipped\n", r.n, r.kmh, r.length);
      return false;
    }
    *full = *first;
    if (g_interim_as_final) full->final = true;
    return true;
  }
  *full = out.back();
  if (interims)
    for (const PsdSummary& p : out)
      if (!p.final) interims->push_back(p);
  return true;
}

// PAXSENSE_ACCURACY_SPECTRA=gaussian: each cruise spectrum's band is replaced by the Welch
// average of a stationary Gaussian process with exactly the model's spectrum, at the ride's true
// load and speed and the level fitted there: a series of the ride's (n_avg + 1)·nperseg/2 samples
// synthesised in the frequency domain (complex normal coefficients, real and imaginary parts each
// of variance P(f)·fs/4M, on a grid of M ≥ 4 × the series' length; P interpolated from the bank's
// fine grid, the noise floor beyond it)
// and averaged by the pipeline's own Welch (dsp::WelchAccumulator, 50 % overlap). Whole-ride
// spectra, which mix speeds, are left as simulated, and so is everything outside the band. Each
// ride draws from a generator of its own (seeded from its simulator seed), so that a run with
// these spectra holds the same rides as one without: the two compare ride by ride.
bool g_gaussian = false;

PsdSummary gaussian_spectrum(const estimate::Estimator& truth, PsdSummary s, double n, double v, std::mt19937_64& rng) {
  if (!s.cruise_only) return s;
  double a = 0;
  truth.neg_log_likelihood(s, n, v, &a);
  std::vector<double> f, p;
  const auto bank = fine_model_psd(truth, s, n, v, a, &f, &p);
  const double nd = truth.options().noise_ug_per_rthz * 1e-6 * kStandardGravity, fs = s.fs_hz;
  const std::size_t N = s.nperseg, length = (s.n_avg + 1) * (N / 2);
  std::size_t m = 1;
  while (m < 4 * length) m <<= 1;
  std::vector<std::complex<double>> X(m / 2 + 1, 0.0);
  std::vector<double> x(m);
  std::normal_distribution<double> z(0.0, 1.0);
  const double step = f[1] - f[0];
  for (std::size_t i = 1; i < m / 2; ++i) {
    const double fi = static_cast<double>(i) * fs / static_cast<double>(m);
    double P = nd * nd;
    if (fi >= f.front() && fi <= f.back()) {
      const double u = (fi - f.front()) / step;
      const std::size_t j = std::min(static_cast<std::size_t>(u), f.size() - 2);
      P = p[j] + (u - static_cast<double>(j)) * (p[j + 1] - p[j]);
    }
    // x = Σ X e^{2πi t i/m} + conj.: each coefficient carries P·fs/m of variance.
    const double sd = std::sqrt(P * fs / (4.0 * static_cast<double>(m)));
    X[i] = {sd * z(rng), sd * z(rng)};
  }
  {
    std::lock_guard lock(dsp::fftw_planner_mutex());
    fftw_plan plan = fftw_plan_dft_c2r_1d(static_cast<int>(m), reinterpret_cast<fftw_complex*>(X.data()), x.data(), FFTW_ESTIMATE);
    fftw_execute(plan);
    fftw_destroy_plan(plan);
  }
  dsp::WelchAccumulator w(dsp::WelchOptions{fs, N, -1});
  w.push(x.data(), length);
  const auto psd = w.psd();
  for (std::size_t k = bank->bin_lo(); k <= bank->bin_hi(); ++k) s.psd[k - s.first_bin] = psd[k];
  s.n_avg = static_cast<std::uint32_t>(w.segments());
  return s;
}

double g_est_seconds = 0;
int g_est_calls = 0;
int g_wide_searches = 0;  // estimates whose deviance called for the table search's wide search
int g_braking_searches = 0;  // interim whole-ride spectra fitted as braking rides too (EstimatorOptions::interim_braking_model)
int g_braking_kept = 0;      // … of which the braking ride's fit was the likelier
int g_poor_fits = 0;      // estimates flagged poor_fit (Estimate::deviance_per_bin above the options' limits)
// PAXSENSE_ACCURACY_HINT: the final summaries estimated with a hint, and the kernel rows of the
// final summaries' table estimates (fine + coarse / 2, a coarse row holding half the bins).
int g_hinted = 0;
double g_final_rows = 0;

// Estimates a simulated ride with `used` (decoded and full precision) and its CRB under `truth`.
bool evaluate(const estimate::Estimator& used, const estimate::Estimator& reference, const estimate::Estimator& truth, const CarClass& real, Row& r, std::mt19937_64& rng,
              const estimate::Estimator* uncalibrated, double* uncal_err) {
  PsdSummary full;
  double vc = 0;
  r.track_seed = rng();
  r.sim_seed = rng();
  std::vector<PsdSummary> interims;
  if (!simulate(real, r, &full, &vc, g_hint ? &interims : nullptr)) return false;
  PsdSummary decoded = decode_summary(encode_summary(full));
  if (g_gaussian) {
    std::mt19937_64 own(r.sim_seed ^ 0x6a09e667f3bcc909ULL);  // the ride's own draws: the same rides as without them
    decoded = gaussian_spectrum(truth, decoded, r.n, vc, own);
    full = decoded;
  }
  try {
    // (PAXSENSE_ACCURACY_HINT: the interim summaries' estimates in turn, as the server makes them.)
    std::optional<estimate::SearchHint> hint;
    for (const PsdSummary& p : interims) {
      try {
        const auto ie = used.estimate(decode_summary(encode_summary(p)), std::nullopt, std::nullopt, hint);
        hint = estimate::search_hint(ie.speed_kmh, ie.n_avg, ie.poor_fit);
      } catch (const estimate::EstimateError&) {
        hint.reset();  // (the server stores no estimate for it: the next is estimated without)
      }
    }
    const auto t0 = std::chrono::steady_clock::now();
    const auto e = used.estimate(decoded, std::nullopt, std::nullopt, hint);
    g_est_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++g_est_calls;
    g_wide_searches += static_cast<int>(e.work.wide_searches);
    g_poor_fits += e.poor_fit ? 1 : 0;
    g_braking_searches += static_cast<int>(e.work.braking_searches);
    g_braking_kept += e.work.braking_searches > 0 && e.ramps == 2 ? 1 : 0;
    r.est = e.passengers;
    r.lo = e.passengers_low;
    r.hi = e.passengers_high;
    g_hinted += static_cast<int>(e.work.hinted);
    g_final_rows += e.work.fine_rows + 0.5 * e.work.coarse_rows;
    r.est_full = used.estimate(full, std::nullopt, std::nullopt, hint).passengers;
    r.est_exact = reference.estimate(decoded).passengers;
    r.speed_est = e.speed_kmh;
    r.deviance_per_bin = e.deviance_per_bin;
    r.k = e.n_avg;
    r.cruise_only = decoded.cruise_only;
    r.crb_sd = crb_sd(truth, decoded, r.n, vc, &r.sb_sd, &r.cb_sd, &r.cbm_sd, &r.sbm_sd);
    if (uncalibrated) *uncal_err = std::fabs(uncalibrated->estimate(decoded).passengers - r.n);
  } catch (const estimate::EstimateError& ex) {
    std::printf("ride: no estimate (%s)\n", ex.what());
    return false;
  }
  return true;
}

Row random_row(std::mt19937_64& rng, int i, double bogie_x) {
  std::uniform_real_distribution<double> U(0, 1);
  Row r{};
  r.n = static_cast<int>(std::lround(250 * U(rng)));
  r.kmh = 30 + 60 * U(rng);
  r.length = std::round(600 + 2400 * U(rng));
  r.track = 3 + static_cast<int>(4 * U(rng)) % 4;
  r.x = (i % 2) ? bogie_x : 0.0;
  r.air = (i / 2) % 2;
  return r;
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
  // The bound with the bins' correlation (crb_sd): what the 1.5 x CRB target asks against what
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
}  // namespace

// `estimator_accuracy ride CLASS PASSENGERS KMH LENGTH TRACK_CLASS SENSOR_X TRACK_SEED SIM_SEED`: one
// ride simulated again from a large-error line of the model-known table, estimated by the table
// search and the exact search of the class, with −ℓ at each estimate. Seven more arguments (TRUE_DM
// TRUE_ES CAL_DM CAL_ES CAL_MASS_SD CAL_LOG_EI_SD CAL_CORR, from a calibrated car's line): the ride
// of that car, estimated with its calibration on the class's table, on a table of its own, and by
// the exact search.
int one_ride(char** a, bool calibrated) {
  const CarClass cls = builtin_car_class(a[0]);
  CarClass car = cls;
  estimate::Calibration cal;
  if (calibrated) {
    car.carbody_mass_kg += std::atof(a[8]);
    car.carbody_pitch_inertia_kgm2 *= car.carbody_mass_kg / cls.carbody_mass_kg;
    car.bending_stiffness_Nm2 *= std::atof(a[9]);
    cal.car_class = cls.name;
    cal.carbody_mass_offset_kg = std::atof(a[10]);
    cal.bending_stiffness_scale = std::atof(a[11]);
    cal.mass_offset_sd_kg = std::atof(a[12]);
    cal.log_stiffness_sd = std::atof(a[13]);
    cal.mass_stiffness_correlation = std::atof(a[14]);
  }
  Row r{};
  r.n = std::atoi(a[1]);
  r.kmh = std::atof(a[2]);
  r.length = std::atof(a[3]);
  r.track = std::atoi(a[4]);
  r.x = std::atof(a[5]);
  r.track_seed = std::strtoull(a[6], nullptr, 10);
  r.sim_seed = std::strtoull(a[7], nullptr, 10);
  PsdSummary full;
  double vc = 0;
  if (!simulate(car, r, &full, &vc)) return 1;
  const PsdSummary d = decode_summary(encode_summary(full));
  if (calibrated) {
    const CarClass used = estimate::apply_calibration(cls, cal);
    const estimate::Estimator shared(cls, cal, estimate::calibrated_options(cal, g_options)),
        own(used, estimate::calibrated_options(cal, g_options)), exact(used, estimate::calibrated_options(cal, exact_options()));
    for (const auto* est : {&shared, &own, &exact}) {
      const auto e = est->estimate(d);
      std::printf("%s: %.1f [%.1f, %.1f] passengers at %.1f km/h, -l %.2f (K %u, %s spectrum)\n",
                  est == &shared ? "table search, class's table" : est == &own ? "table search, own table" : "exact search", e.passengers,
                  e.passengers_low, e.passengers_high, e.speed_kmh, e.neg_log_likelihood, e.n_avg, d.cruise_only ? "cruise" : "whole-ride");
    }
    return 0;
  }
  const estimate::Estimator table(car, g_options), exact(car, exact_options());
  for (const auto* est : {&table, &exact}) {
    const auto e = est->estimate(d);
    std::printf("%s search: %.1f [%.1f, %.1f] passengers at %.1f km/h, -l %.2f (K %u, %s spectrum)\n", est == &table ? "table" : "exact", e.passengers,
                e.passengers_low, e.passengers_high, e.speed_kmh, e.neg_log_likelihood, e.n_avg, d.cruise_only ? "cruise" : "whole-ride");
  }
  return 0;
}

int main(int argc, char** argv) {
  for (const auto& [name, value] : {std::pair{"PAXSENSE_ACCURACY_FLEET_ACCEL", &g_fleet_accel}, std::pair{"PAXSENSE_ACCURACY_SERVICE_ACCEL", &g_options.ramp_accel_mps2}})
    if (const char* v = std::getenv(name); v && *v) {
      char* end = nullptr;
      *value = std::strtod(v, &end);
      const auto problem = estimate::service_accel_problem(*value);
      if (*end || problem) {
        std::fprintf(stderr, "estimator_accuracy: %s %s\n", name, problem ? problem->c_str() : "must be a number (m/s^2)");
        return 2;
      }
    }
  // A number from the environment within [lo, hi]; false (after saying so) when it is not one.
  auto env_number = [](const char* name, double lo, double hi, const char* range, double* out) {
    const char* v = std::getenv(name);
    if (!v || !*v) return true;
    char* end = nullptr;
    const double d = std::strtod(v, &end);
    if (*end || !(d >= lo && d <= hi)) {
      std::fprintf(stderr, "estimator_accuracy: %s must be %s\n", name, range);
      return false;
    }
    *out = d;
    return true;
  };
  if (!env_number("PAXSENSE_ACCURACY_INTERIM", 10, 600, "10-600 (seconds into the ride)", &g_interim_s) ||
      !env_number("PAXSENSE_ACCURACY_WIDE_SEARCH_DEVIANCE", 0, 1000, "0-1000 (per bin; 0: no wide search)", &g_options.wide_search_deviance) ||
      !env_number("PAXSENSE_ACCURACY_FEW_SEGMENTS_FACTOR", 0.1, 100, "0.1-100", &g_options.interval_few_segments_factor))
    return 2;
  if (g_interim_s > 0) {
    std::printf("interim summaries: each ride estimated from the ride so far %.0f s after it started (PAXSENSE_ACCURACY_INTERIM)\n", g_interim_s);
    if (const char* f = std::getenv("PAXSENSE_ACCURACY_INTERIM_AS_FINAL"); f && std::string(f) == "1") {
      g_interim_as_final = true;
      std::printf("  each marked final: modelled as a finished ride, both ramps (PAXSENSE_ACCURACY_INTERIM_AS_FINAL)\n");
    }
    if (const char* f = std::getenv("PAXSENSE_ACCURACY_INTERIM_ONE_MODEL"); f && std::string(f) == "1") {
      g_options.interim_braking_model = false;
      std::printf("  whole-ride spectra modelled as the ride so far only, not as a braking ride too (PAXSENSE_ACCURACY_INTERIM_ONE_MODEL)\n");
    }
  }
  if (const char* f = std::getenv("PAXSENSE_ACCURACY_BEST_MODE"); f && std::string(f) == "1") {
    g_options.average_speed_modes = false;
    std::printf("point estimates: the best speed mode's load, not averaged over the modes (PAXSENSE_ACCURACY_BEST_MODE)\n");
  }
  if (const char* f = std::getenv("PAXSENSE_ACCURACY_HINT"); f && std::string(f) == "1") {
    if (g_interim_s > 0 && std::fmod(g_interim_s, kHintInterimS) != 0) {
      std::fprintf(stderr, "estimator_accuracy: with PAXSENSE_ACCURACY_HINT, PAXSENSE_ACCURACY_INTERIM must be a multiple of 20 s\n");
      return 2;
    }
    g_hint = true;
    std::printf("hints: each summary estimated after the ride's interim summaries before it (every 20 s), each with the hint of the one before "
                "(PAXSENSE_ACCURACY_HINT)\n");
  }
  if (const char* v = std::getenv("PAXSENSE_ACCURACY_MIN_CRUISE_SEGMENTS"); v && *v) {
    char* end = nullptr;
    const long n = std::strtol(v, &end, 10);
    if (*end || n < 1 || n > 1000) {
      std::fprintf(stderr, "estimator_accuracy: PAXSENSE_ACCURACY_MIN_CRUISE_SEGMENTS must be 1-1000\n");
      return 2;
    }
    g_min_cruise_segments = static_cast<std::size_t>(n);
  }
  if ((argc == 10 || argc == 17) && std::string(argv[1]) == "ride") {
    try {
      return one_ride(argv + 2, argc == 17);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "estimator_accuracy ride: %s\n", e.what());
      return 2;
    }
  }
  if (argc > 1 && std::string(argv[1]) == "ride") {
    std::fprintf(stderr, "usage: estimator_accuracy ride CLASS PASSENGERS KMH LENGTH TRACK_CLASS SENSOR_X TRACK_SEED SIM_SEED "
                         "[TRUE_DM TRUE_ES CAL_DM CAL_ES CAL_MASS_SD CAL_LOG_EI_SD CAL_CORR]\n");
    return 2;
  }
  if (const char* spectra = std::getenv("PAXSENSE_ACCURACY_SPECTRA"); spectra && *spectra) {
    if (std::string(spectra) != "gaussian") {
      std::fprintf(stderr, "estimator_accuracy: PAXSENSE_ACCURACY_SPECTRA must be 'gaussian' or unset\n");
      return 2;
    }
    g_gaussian = true;
    std::printf("spectra: each cruise spectrum's band from a Gaussian process with the model's spectrum (PAXSENSE_ACCURACY_SPECTRA=gaussian)\n");
  }
  std::printf("fleet's traction and braking %.2f m/s^2, the estimators assume %.2f; cruise spectra from %zu segments\n", g_fleet_accel,
              g_options.ramp_accel_mps2, g_min_cruise_segments ? g_min_cruise_segments : SummarizerOptions{}.min_cruise_segments);
  const int rides = argc > 1 ? std::atoi(argv[1]) : 960;
  const int cars = argc > 2 ? std::atoi(argv[2]) : 12;
  const int labels = argc > 3 ? std::atoi(argv[3]) : 10;
  const unsigned long long seed = argc > 4 ? std::strtoull(argv[4], nullptr, 10) : 20261213;
  if (rides < 1 || cars < 0 || labels < 2 || labels > 10) {
    std::fprintf(stderr, "usage: estimator_accuracy [RIDES=960] [CARS=12] [LABELLED_RIDES_PER_CAR=10, 2-10] [SEED=20261213]\n");
    return 2;
  }
  const CarClass steel = builtin_car_class("metro-zhou2009"), air = builtin_car_class("metro-zhou2009-air");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);

  // 1. Model known: every simulated car is exactly its class.
  {
    const estimate::Estimator est_steel(steel, g_options), est_air(air, g_options);
    const estimate::Estimator ref_steel(steel, exact_options()), ref_air(air, exact_options());
    const estimate::Estimator truth_steel(steel, truth_options()), truth_air(air, truth_options());
    std::vector<Row> rows;
    for (int i = 0; i < rides; ++i) {
      Row r = random_row(rng, i, steel.bogie_half_distance_m);
      const auto& est = r.air ? est_air : est_steel;
      if (evaluate(est, r.air ? ref_air : ref_steel, r.air ? truth_air : truth_steel, r.air ? air : steel, r, rng, nullptr, nullptr))
        rows.push_back(r);
    }
    report("Model known (car = its class)", rows);
  }
  // 2. Real cars differ from their class (carbody mass +-1.5 t, EI +-5 %); each is calibrated on
  //    `labels` labelled rides (loads evenly 0-225, sensor at the centre; the issue allows at most
  //    10) and then tested on unseen rides. The labelled rides draw from their own generator, so
  //    that the test rides are the same whatever their number.
  if (cars > 0) {
    std::vector<Row> rows;
    double uncal_sum = 0;
    int uncal_n = 0;
    const int per_car = std::max(1, rides / cars);
    for (int c = 0; c < cars; ++c) {
      const CarClass& cls = (c % 2) ? air : steel;
      CarClass real = cls;
      real.name = cls.name + "-car" + std::to_string(c);
      const double dm = -1500 + 3000 * U(rng), es = 0.95 + 0.1 * U(rng);
      real.carbody_mass_kg += dm;
      real.carbody_pitch_inertia_kgm2 *= real.carbody_mass_kg / cls.carbody_mass_kg;
      real.bending_stiffness_Nm2 *= es;
      std::vector<estimate::LabelledRide> labelled;
      std::mt19937_64 label_rng(rng());
      for (int k = 0; k < labels; ++k) {
        Row r{};
        r.n = static_cast<int>(std::lround(225.0 * k / (labels - 1)));
        r.kmh = 40 + 40 * U(label_rng);
        r.length = 1800;
        r.track = 3 + static_cast<int>(4 * U(label_rng)) % 4;
        PsdSummary full;
        double vc;
        r.track_seed = label_rng();
        r.sim_seed = label_rng();
        if (simulate(real, r, &full, &vc)) labelled.push_back({decode_summary(encode_summary(full)), static_cast<double>(r.n), {}});
      }
      estimate::Calibration cal;
      try {
        cal = estimate::calibrate(cls, labelled, g_options);
      } catch (const estimate::CalibrationError& e) {
        std::printf("car %d: calibration failed: %s\n", c, e.what());
        continue;
      }
      std::printf("car %d (%s): true mass offset %+.0f kg, EI x%.3f; calibrated %+.0f +- %.0f kg, EI x%.3f +- %.3f (corr %+.2f) on %zu rides\n", c,
                  cls.name.c_str(), dm, es, cal.carbody_mass_offset_kg, cal.mass_offset_sd_kg, cal.bending_stiffness_scale,
                  cal.bending_stiffness_scale * cal.log_stiffness_sd, cal.mass_stiffness_correlation, labelled.size());
      const estimate::Estimator used(cls, cal, estimate::calibrated_options(cal, g_options)),
          used_exact(estimate::apply_calibration(cls, cal), estimate::calibrated_options(cal, exact_options())), truth(real, truth_options()),
          raw(cls, g_options);
      for (int i = 0; i < per_car; ++i) {
        Row r = random_row(rng, i, cls.bogie_half_distance_m);
        r.air = c % 2;
        r.calibrated = true, r.true_dm = dm, r.true_es = es, r.cal = cal;
        double ue = 0;
        if (evaluate(used, used_exact, truth, real, r, rng, &raw, &ue)) {
          rows.push_back(r);
          uncal_sum += ue;
          ++uncal_n;
        }
      }
    }
    const std::string heading = "Calibrated cars (each car differs from its class; calibrated on " + std::to_string(labels) + " labelled rides)";
    report(heading.c_str(), rows);
    std::printf("same rides without calibration (class model): MAE %.2f\n", uncal_sum / std::max(1, uncal_n));
  }
  std::printf("estimator time: %.2f ms per estimate (mean of %d incl. building each car's tables; bench/estimator_bench "
              "measures the speed)\n",
              1e3 * g_est_seconds / g_est_calls, g_est_calls);
  std::printf("wide searches (the table search's fit far worse than the model's scatter, EstimatorOptions::wide_search_deviance): %d of %d estimates\n",
              g_wide_searches, g_est_calls);
  std::printf("interim whole-ride spectra fitted as braking rides too (EstimatorOptions::interim_braking_model): %d of %d estimates, the braking "
              "fit kept in %d\n",
              g_braking_searches, g_est_calls, g_braking_kept);
  std::printf("final summaries' kernel rows (fine + coarse/2): %.1f a table estimate; with a hint (PAXSENSE_ACCURACY_HINT): %d of %d\n",
              g_final_rows / std::max(1, g_est_calls), g_hinted, g_est_calls);
  std::printf("poor fits (Estimate::poor_fit, EstimatorOptions::poor_fit_deviance): %d of %d estimates\n", g_poor_fits, g_est_calls);
  return 0;
}
