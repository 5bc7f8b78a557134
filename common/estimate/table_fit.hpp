#pragma once
// The table search's fit of one summary against one speed table (table_search.hpp): −ℓ at
// the table's grid points in the float kernels (level_terms.hpp), its level profiled by Newton
// steps, on the table's fine and coarse rows or, for a whole-ride spectrum, on the cruise and
// ramp rows mixed as the ride's speed profile gives them; the fine points it has evaluated kept
// for the rest of the estimate; the variance inflation and deviance at a fit. Internal to
// common/estimate and included by the table search's translation units (table_search*.cpp),
// whose flags (-O3, common/CMakeLists.txt) it is built with, so that its calls inline into the
// search's loops. Not thread-safe within one object; its buffers are per thread (one TableFit a
// thread at a time).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "common/estimate/estimator.hpp"
#include "common/estimate/level_terms.hpp"
#include "common/estimate/search_terms.hpp"
#include "common/estimate/speed_table.hpp"
#include "common/estimate/welch_model.hpp"

namespace paxsense::estimate::detail {

// A fine grid point's −ℓ from TableFit::approx or TableFit::exact and the level it ended at
// (TableFit::evaluated).
struct Evaluated {
  std::uint32_t generation = 0, key = 0;
  double value = 0, log_level = 0;
};
inline constexpr std::size_t kEvaluatedBits = 10, kEvaluated = std::size_t{1} << kEvaluatedBits;
inline thread_local std::array<Evaluated, kEvaluated> t_evaluated{};
inline thread_local std::uint32_t t_generation = 0;

// One thread's buffers of a TableFit, kept from one estimate to the next so that an estimate
// allocates nothing once they have grown. The constructor sizes and fills them.
struct FitScratch {
  std::vector<double> pc, pc2, prior_at;
  std::vector<float> pf, x, pf2, xc;
};
inline thread_local FitScratch t_fit_scratch;

// One summary against one speed table: −ℓ on the table's grid points.
class TableFit {
 public:
  TableFit(const SpeedTable& t, const PsdSummary& s, double noise_floor, const std::optional<Prior>& prior, double ramp_accel,
           const std::optional<TrackPrior>& track)
      : t_(t), nb_(t.bins()), ns_(t.row_stride()), cnb_(t.coarse_bins()), cns_(t.coarse_row_stride()), k_(static_cast<double>(s.n_avg)), n0_(noise_floor), lp_(track) {
    const std::size_t lo = t.bank().bin_lo();
    pf_.assign(ns_, 0.0f);
    pc_.resize(nb_);
    x_.assign(ns_, 0.0f);
    for (std::size_t b = 0; b < nb_; ++b) {
      const double p = s.psd[lo + b - s.first_bin];
      pf_[b] = static_cast<float>(p);
      pc_[b] = std::max(p - n0_, 0.1 * p);
    }
    // The coarse rows' bin pairs.
    pf2_.assign(cns_, 0.0f);
    pc2_.resize(cnb_);
    xc_.assign(cns_, 0.0f);
    for (std::size_t k = 0; k < cnb_; ++k) {
      const double pm = 0.5 * (s.psd[lo + 2 * k - s.first_bin] + s.psd[lo + 2 * k + 1 - s.first_bin]);
      pf2_[k] = static_cast<float>(pm);
      pc2_[k] = std::max(pm - n0_, 0.1 * pm);
    }
    if (!s.cruise_only && ramp_accel > 0) {
      ride_s_ = static_cast<double>(s.ride_end_ms - s.ride_start_ms) / 1000.0;
      ramp_accel_ = ramp_accel;
      ramps_ = ride_ramps(s.final);
    }
    if (t.speeds() * t.loads() > 0x7fffffffu) throw std::length_error("table search: more grid points than its record's keys hold");
    prior_at_.assign(t.loads(), 0.0);
    if (prior)
      for (std::size_t j = 0; j < t.loads(); ++j) prior_at_[j] = prior_term(*prior, t.load(j));
  }

  // Starts a scan: the level from the noise-corrected spectrum in closed form at (i, j). The
  // scan's first approx() is at (i, j): where that fine point is kept already, it gives the level
  // it ended at there and nothing is read here. (A first interim summary's candidates start
  // where their cells' refinement ended: on estimator_bench's 20 s summaries 7.0 of 19.6
  // restarts an estimate so skipped, 51.2 → 50.1 µs in one quiet spell; of cruise spectra's
  // 13.7, 0.1; of whole rides' 16.1, 0.9; the estimates the same.)
  void restart(std::size_t i, std::size_t j, bool coarse = false) {
    if (!coarse && is_kept(i, j)) return;
    const std::size_t nb = coarse ? cnb_ : nb_;
    const double* pc = coarse ? pc2_.data() : pc_.data();
    const double q = with_row(i, j, coarse, [&](const auto& x) {
      double sum = 0;
#pragma omp simd reduction(+ : sum)
      for (std::size_t b = 0; b < nb; ++b) sum += pc[b] * x[b];
      return sum;
    });
    la_ = std::log(std::max(q / static_cast<double>(nb), 1e-300));
  }

  // −ℓ with the level profiled by Newton steps in float from the level of the previous call
  // (which it then updates), stopped once a step is below 0.5 in ln a and finished by that
  // step's quadratic: for scans along the grid, where the level changes little between points
  // and one step is the rule (measured: the same estimates as with a 0.05 stop).
  // A whole ride's rows are not made: the kernel mixes them bin by bin (level_terms_ride_f).
  // A fine grid point's value is kept for the rest of the estimate, with the level it ended
  // at, and given again when the search comes back to the point (evaluated(), below).
  double approx(std::size_t i, std::size_t j, bool coarse = false) {
    if (coarse) return approx_at(i, j, true);
    return kept(i, j, false, [&] { return approx_at(i, j, false); });
  }
  // approx() without the record: the kernels' Newton steps at (i, j).
  double approx_at(std::size_t i, std::size_t j, bool coarse) {
    if (ride_s_ > 0)
      return with_ride_rows(ride_at(i, coarse), j, coarse,
                            [&](const auto& rr) { return newton(coarse, nullptr, &la_, [&](double la) { return ride_terms(rr, coarse, la); }); }) +
             prior_at_[j];
    return with_row(i, j, coarse, [&](const auto& x) { return newton_f(x, sum_ln_m_, coarse, nullptr, &la_); }) + prior_at_[j];
  }

  // Asks the memory system for fine grid point (i, j)'s rows ahead of their use: a load step
  // is a row of the table's length in speeds away (about 0.5 MB), beyond the hardware's
  // prefetchers, so each such row would otherwise wait for memory when its kernel reads it.
  void prefetch(std::size_t i, std::size_t j) const {
    if (is_kept(i, j)) return;  // (read already)
    const std::uint16_t* ramp = nullptr;
    if (ride_s_ > 0) {
      const RideAt at = ride_at(i, false);
      i = at.ic, ramp = t_.ramp(i, j).v;
    }
    __builtin_prefetch(t_.sum_log_at(i, j));
    prefetch_lines(t_.inv(i, j).v, ns_ * sizeof(std::uint16_t));
    if (ramp) prefetch_lines(ramp, ns_ * sizeof(std::uint16_t));
  }
  // Each 64-byte line of [p, p + bytes) (a row need not start on one).
  static void prefetch_lines(const void* p, std::size_t bytes) {
    const auto begin = reinterpret_cast<std::uintptr_t>(p), end = begin + bytes;
    for (std::uintptr_t a = begin & ~std::uintptr_t{63}; a < end; a += 64) __builtin_prefetch(reinterpret_cast<const void*>(a));
  }

  // The deviance of a fit over the band (saturated_neg_log_likelihood), from the value −ℓ at
  // load grid index j and ln level (its priors taken off again): about the number of bins when
  // the model holds (χ² with 2K degrees of freedom per bin).
  double deviance(double value, std::size_t j, double log_level) const {
    if (!saturated_) saturated_ = saturated_neg_log_likelihood(pf_.data(), nb_, k_);
    return 2 * (value - prior_at_[j] - lp_.value(log_level) - *saturated_);
  }
  // A whole ride's spectrum modelled with `ramps` ramps from here on (ride_ramps: 1 the ride so
  // far, 2 with its braking ramp); the values kept of the other model are forgotten.
  void use_ramps(int ramps) {
    ramps_ = ramps;
    for (RideSlot& slot : ride_slots_) slot = RideSlot{};
    generation_ = next_generation();
    evaluated_count_ = 0;
  }
  // The ramps of the speed profile fitted: 0 for a cruise spectrum (Estimate::ramps).
  int ramps() const { return ride_s_ > 0 ? ramps_ : 0; }
  // ln of the level the last call ended at, and the level the next call starts from.
  double log_level() const { return la_; }
  void start_from(double log_level) { la_ = log_level; }
  // The kernel rows evaluated so far (Estimate::work).
  const SearchWork& work() const { return work_; }
  SearchWork& work() { return work_; }

  // The coarse scans at three loads at once: −ℓ at coarse speed c and loads j[0..2] into
  // out[0..2], as approx(c, j[r], true) would give with each load's level carried from that
  // load's previous call (the first Newton step of the three in one level_terms_f3 call).
  void restart_coarse3(const std::size_t (&j)[3], std::size_t c = 0) {
    for (int r = 0; r < 3; ++r) restart(c, j[r], true), la3_[r] = la_;
  }
  void approx_coarse3(std::size_t c, const std::size_t (&j)[3], double (&out)[3]) {
    if (ride_s_ > 0) {  // the three rows share coarse speed c, so one ride profile
      const RideAt at = ride_at(c, true);
      CoarseRideRows rr[3];
      const float *x[3], *ramp[3];
      double sl[3];
      for (int r = 0; r < 3; ++r) rr[r] = coarse_ride_rows(at, j[r]), x[r] = rr[r].x, ramp[r] = rr[r].ramp, sl[r] = rr[r].sum_ln_m;
      LevelTerms t[3];
      work_.coarse_rows += 3;
      level_terms_ride_f3(x, ramp, at.cruise_share, at.ramp_share, pf2_.data(), cnb_, cns_, la3_, n0_, sl, t);
      for (int r = 0; r < 3; ++r)
        out[r] = newton(true, &t[r], &la3_[r], [&](double la) { return ride_terms(rr[r], true, la); }) + prior_at_[j[r]];
      return;
    }
    const float* x[3];
    double sl[3];
    for (int r = 0; r < 3; ++r) x[r] = float_row(c, j[r], true), sl[r] = sum_ln_m_;
    LevelTerms t[3];
    work_.coarse_rows += 3;
    level_terms_f3(x, pf2_.data(), cnb_, cns_, la3_, n0_, sl, t);
    for (int r = 0; r < 3; ++r) out[r] = newton_f(x[r], sl[r], true, &t[r], &la3_[r]) + prior_at_[j[r]];
  }

  // Newton in ln a on a float or packed row from *la (updated), the first step's terms given or not.
  template <class Row>
  double newton_f(const Row& x, double sum_ln_m, bool coarse, const LevelTerms* first, double* la) const {
    return newton(coarse, first, la, [&](double l) {
      ++(coarse ? work_.coarse_rows : work_.fine_rows);
      return coarse ? level_terms_f(x, pf2_.data(), cnb_, cns_, l, n0_, sum_ln_m) : level_terms_f(x, pf_.data(), nb_, ns_, l, n0_, sum_ln_m);
    });
  }
  // The same with terms(ln a) from any float kernel.
  template <class Terms>
  double newton(bool coarse, const LevelTerms* first, double* la, Terms&& terms) const {
    const double k = coarse ? 2 * k_ : k_;  // a pair's mean has twice the Welch averages
    double total = 0;
    for (int it = 0; it < 8; ++it) {
      const LevelTerms t = it == 0 && first ? *first : terms(*la);
      const double G = k * t.g + lp_.grad(*la), H = k * t.h + lp_.iv;
      total = k * t.nll + lp_.value(*la);
      const double step = H > 0 ? std::clamp(-G / H, -1.0, 1.0) : -std::copysign(0.5, G);
      *la += step;
      if (H > 0 && std::fabs(step) < 0.5) {
        total -= 0.5 * G * G / H;
        break;
      }
    }
    return total;
  }

  // The Whittle fit's variance inflation for the load and its information at grid point (i, j)
  // and level a (detail::load_variance_inflation, search_terms.hpp), from the model E = a·m + N0 there, at loads
  // j0 < j1 and speeds i0 < i1 either side. Scratch per thread, no allocation once warm.
  Inflation load_variance_inflation(std::size_t i, std::size_t j, std::size_t i0, std::size_t i1, std::size_t j0, std::size_t j1,
                                    double level, const PsdSummary& s) {
    thread_local std::vector<double> buf;
    buf.resize(7 * nb_);
    double *e = buf.data(), *g = e + nb_, *gv = g + nb_, *work = gv + nb_;
    auto model_into = [&](std::size_t ii, std::size_t jj, double* out, double sign) {
      with_row(ii, jj, false, [&](const auto& x) {
        for (std::size_t b = 0; b < nb_; ++b) out[b] += sign * (level / static_cast<double>(x[b]) + n0_);
      });
    };
    std::fill(buf.begin(), buf.begin() + 3 * nb_, 0.0);
    model_into(i, j, e, 1.0);
    model_into(i, j1, g, 1.0), model_into(i, j0, g, -1.0);
    model_into(i1, j, gv, 1.0), model_into(i0, j, gv, -1.0);
    return detail::load_variance_inflation(e, g, gv, nb_, std::max(t_.load(j1) - t_.load(j0), 1e-9), n0_, s, work);
  }

  // −ℓ with the level profiled out by Newton to convergence (warm-started from the last level),
  // on the float kernels like the scans (a whole ride's row mixed inside level_terms_ride_f):
  // their rounding, about 1e-6 of the terms' magnitudes summed over the band, is K·1e-4 in −ℓ
  // at most, against an interval threshold of 2.3 and a profile that rises ~0.4 per load step.
  // (The double kernel this replaced, at twice the cost of a call, gave every table of
  // estimator_accuracy 240 12 the same to its last printed digit: docs/accuracy.md.)
  double exact(std::size_t i, std::size_t j, double* level = nullptr) {
    const double v = kept(i, j, true, [&] { return exact_at(i, j); });
    if (level) *level = std::exp(la_);
    return v;
  }
  // exact() without the record; la_ is left at the fitted level.
  double exact_at(std::size_t i, std::size_t j) {
    const bool ride = ride_s_ > 0;
    const FineRideRows rr = ride ? fine_ride_rows(ride_at(i, false), j) : FineRideRows{t_.inv(i, j), {nullptr, 1.0f}, 0, 0, t_.sum_log(i, j)};
    double la = la_, total = 0;
    for (int it = 0; it < 16; ++it) {
      if (!ride) ++work_.fine_rows;  // (ride_terms counts its own)
      const LevelTerms t = ride ? ride_terms(rr, false, la) : level_terms_f(rr.x, pf_.data(), nb_, ns_, la, n0_, rr.sum_ln_m);
      const double G = k_ * t.g + lp_.grad(la), H = k_ * t.h + lp_.iv;
      const double step = H > 0 ? std::clamp(-G / H, -2.0, 2.0) : -std::copysign(0.5, G);
      total = k_ * t.nll + lp_.value(la);
      if (H > 0 && std::fabs(step) < 1e-2) {
        // Converged: the Newton step's own quadratic gives the minimum. Its error is of order
        // T·step³/6 with T, the third derivative in ln a, of the order of K·bins (~5 000): below
        // 1e-3 in −ℓ at a step of 1e-2, against an interval threshold of 2.3. (A stop at 1e-3
        // took 56 exact-phase kernel calls per estimate instead of 42, for estimates that differ by
        // 2e-4 passengers at most on estimator_bench's 24 rides; estimator_accuracy 240 12 with
        // this and the search's profile walk (table_search_profile.cpp, step 3): every table the same to its last printed digit.)
        total -= 0.5 * G * G / H;
        la += step;
        break;
      }
      la += step;
    }
    la_ = la;
    return total + prior_at_[j];
  }

 private:
  // f(x) of the row x of 1/m_k at grid point (i, j), with sum_ln_m_ = Σ ln m_k (but
  // for a whole ride's row: float_row): the table's packed fine row (a PackedRow), or a float row
  // (float_row: the coarse copy's, or a whole ride's made).
  template <class F>
  auto with_row(std::size_t i, std::size_t j, bool coarse, F&& f) -> std::invoke_result_t<F&, const float*> {
    if (coarse || ride_s_ > 0) return f(float_row(i, j, coarse));
    sum_ln_m_ = t_.sum_log(i, j);
    return f(t_.inv(i, j));
  }
  // The row of 1/m_k at grid point (i, j) in float: the coarse copy's row, with sum_ln_m_; or a
  // whole ride's (fine or coarse) made in x_ or xc_, without it (sum_ln_m_ NaN: the callers of a
  // whole ride's row, a scan's first level and the variance inflation, use the row only). (Not
  // for a cruise spectrum's fine rows, which the table holds packed: with_row.)
  const float* float_row(std::size_t i, std::size_t j, bool coarse) {
    if (ride_s_ <= 0) {
      sum_ln_m_ = t_.coarse_sum_log(i, j);
      return t_.coarse_inv(i, j);
    }
    float* out = coarse ? xc_.data() : x_.data();
    with_ride_rows(ride_at(i, coarse), j, coarse, [&](const auto& rr) {
      ride_row_values_f(rr.x, rr.ramp, coarse ? cns_ : ns_, rr.cruise_share, rr.ramp_share, out);
    });
    sum_ln_m_ = std::numeric_limits<double>::quiet_NaN();
    return out;
  }

  // A whole ride at cruise speed index i (coarse speed index if coarse), as WelchModel::over_ride
  // on the table's grid: the speed index ic its rows are taken at (a ride too short to reach a
  // speed below the table's lowest uses the lowest), cc the coarse one, and the time shares.
  struct RideAt {
    std::size_t ic, cc;
    double cruise_share, ramp_share;
  };
  // The scans come back to the same speeds (a load scan stays at one, a refinement around one),
  // so the last few are kept, by fine speed index (i + i/kCoarse: the coarse speeds, every
  // kCoarse-th fine one, take different slots too, for the whole-ride rescan).
  RideAt ride_at(std::size_t i, bool coarse) const {
    if (coarse) i *= SpeedTable::kCoarse;
    RideSlot& slot = ride_slots_[(i + i / SpeedTable::kCoarse) % kRideSlots];
    if (slot.i == i) return slot.at;
    const double v = t_.speed(i);
    const RideProfile prof = ride_profile(v, ride_s_, ramp_accel_, ramps_);
    // A ride that reaches its cruise speed peaks at grid speed i itself.
    const auto ic = prof.peak_mps == v ? i : static_cast<std::size_t>(std::lround(t_.speed_index(prof.peak_mps)));
    const std::size_t cc = std::min(t_.coarse_speeds() - 1, (ic + SpeedTable::kCoarse / 2) / SpeedTable::kCoarse);
    slot = {i, {ic, cc, prof.cruise_share, prof.ramp_share}};
    return slot.at;
  }
  struct RideSlot {
    std::size_t i = static_cast<std::size_t>(-1);
    RideAt at{};
  };
  static constexpr std::size_t kRideSlots = 16;
  mutable RideSlot ride_slots_[kRideSlots];
  // Its rows at load j, with the cruise row's Σ ln m: the coarse copy's in float, the fine ones
  // packed; with_ride_rows gives f(the one or the other).
  template <class Row>
  struct RideRowsOf {
    Row x, ramp;
    double cruise_share, ramp_share, sum_ln_m;
  };
  using CoarseRideRows = RideRowsOf<const float*>;
  using FineRideRows = RideRowsOf<PackedRow>;
  CoarseRideRows coarse_ride_rows(const RideAt& at, std::size_t j) const {
    return {t_.coarse_inv(at.cc, j), t_.coarse_ramp(at.ic, j), at.cruise_share, at.ramp_share, t_.coarse_sum_log(at.cc, j)};
  }
  FineRideRows fine_ride_rows(const RideAt& at, std::size_t j) const {
    return {t_.inv(at.ic, j), t_.ramp(at.ic, j), at.cruise_share, at.ramp_share, t_.sum_log(at.ic, j)};
  }
  template <class F>
  auto with_ride_rows(const RideAt& at, std::size_t j, bool coarse, F&& f) const -> std::invoke_result_t<F&, const CoarseRideRows&> {
    return coarse ? f(coarse_ride_rows(at, j)) : f(fine_ride_rows(at, j));
  }
  // The float terms of such rows at ln a, the kernel mixing them bin by bin.
  template <class Row>
  LevelTerms ride_terms(const RideRowsOf<Row>& rr, bool coarse, double la) const {
    ++(coarse ? work_.coarse_rows : work_.fine_rows);
    return coarse ? level_terms_ride_f(rr.x, rr.ramp, rr.cruise_share, rr.ramp_share, pf2_.data(), cnb_, cns_, la, n0_, rr.sum_ln_m)
                  : level_terms_ride_f(rr.x, rr.ramp, rr.cruise_share, rr.ramp_share, pf_.data(), nb_, ns_, la, n0_, rr.sum_ln_m);
  }

  // The fine grid points approx() (and, apart, exact()) has evaluated in this estimate. The
  // candidates' descents come back to points already evaluated (their paths merge; a cell's
  // refinement and a load scan can meet): 16 % of a whole ride's fine approx() calls and 7 % of
  // a cruise spectrum's on estimator_bench's rides; and the interval's profile starts at the
  // best candidate's exact fit, and the track level is fitted again at the estimate (2.4 of
  // 26–39 exact() calls). An open-addressed table per thread, its entries valid for one
  // generation (one TableFit); nullptr once it is three quarters full (then nothing is kept).
  // compute() (approx_at or exact_at, which leave la_ at the point's level) at (i, j), or the value
  // and level kept from its first call in this estimate.
  template <class F>
  double kept(std::size_t i, std::size_t j, bool exact, F&& compute) {
    Evaluated* e = evaluated(i, j, exact);
    if (e && e->generation == generation_) {
      la_ = e->log_level;
      return e->value;
    }
    const double v = compute();
    if (e) *e = {generation_, point_key(i, j, exact), v, la_}, ++evaluated_count_;
    return v;
  }
  // Whether approx() has a value kept at (i, j).
  bool is_kept(std::size_t i, std::size_t j) const {
    const Evaluated* e = evaluated(i, j);
    return e && e->generation == generation_;
  }
  Evaluated* evaluated(std::size_t i, std::size_t j, bool exact = false) const {
    if (evaluated_count_ >= kEvaluated * 3 / 4) return nullptr;
    const std::uint32_t k = point_key(i, j, exact);  // (i·loads + j < 2^31: the constructor checks)
    std::size_t h = (k * 2654435761u) >> (32 - kEvaluatedBits);
    while (t_evaluated[h].generation == generation_ && t_evaluated[h].key != k) h = (h + 1) % kEvaluated;
    return &t_evaluated[h];
  }
  std::uint32_t point_key(std::size_t i, std::size_t j, bool exact = false) const {
    return static_cast<std::uint32_t>(i * t_.loads() + j) | (exact ? 0x80000000u : 0u);
  }
  static std::uint32_t next_generation() {
    if (++t_generation == 0) {  // wrapped: entries of old generations could match again
      t_evaluated.fill({});
      t_generation = 1;
    }
    return t_generation;
  }
  std::uint32_t generation_ = next_generation();
  std::size_t evaluated_count_ = 0;

  const SpeedTable& t_;
  std::size_t nb_, ns_, cnb_, cns_;
  double k_, n0_;
  LevelPrior lp_;
  mutable std::optional<double> saturated_;  // K·Σ (ln P + 1), deviance()'s, once asked for
  std::vector<double>&pc_ = t_fit_scratch.pc, &pc2_ = t_fit_scratch.pc2, &prior_at_ = t_fit_scratch.prior_at;
  std::vector<float>&pf_ = t_fit_scratch.pf, &x_ = t_fit_scratch.x, &pf2_ = t_fit_scratch.pf2, &xc_ = t_fit_scratch.xc;
  double ride_s_ = 0, ramp_accel_ = 0, la_ = 0, sum_ln_m_ = 0;  // la_: ln of the current level
  int ramps_ = 2;                                               // ride_ramps(s.final)
  double la3_[3] = {0, 0, 0};  // the coarse scans' levels
  mutable SearchWork work_;  // kernel rows evaluated so far
};

}  // namespace paxsense::estimate::detail
