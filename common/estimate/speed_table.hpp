#pragma once
// The model's expected Welch values precomputed on a (speed, load) grid, so that the estimator's
// search costs a dot product per point instead of a model evaluation (fine grid × 4 wheelsets ×
// Hann kernel, ~10 µs).
//
// Speeds v_lo … v_hi lie on a grid uniform in slowness 1/V: the wheel-delay phases ω·Δx/V are
// linear in 1/V, so one step moves the phase of the widest wheel pair at the band's top
// frequency by the same max_phase_rad everywhere. Loads are every load_stride-th point of the
// bank's grid. Per grid point the table holds 1/m_k (m_k: WelchModel::at) in 16 bits
// (packed_row.hpp: within 4.9e-4, each load's rows at a scale of their own; half the bytes a
// search reads, against floats) and Σ_k ln m_k of the entries as packed, which is all the
// noise-free, level-profiled likelihood needs:
//   min_a Σ_k [ln(a m_k) + P_k/(a m_k)] = B ln(Σ_k P_k/m_k / B) + Σ_k ln m_k + B   (B bins)
// A coarse copy for the first scan holds every kCoarse-th speed with m_k averaged over the
// neighbouring fine speeds (triangular weights over ±kCoarse steps): the model of a speed known
// only to within a coarse step, whose comb is blurred where the fine grid resolves it, so that
// a scan of the coarse speeds does not step over a narrow minimum. Its bins are pairs of the
// fine bins (m averaged over bins 2k and 2k+1; an odd last bin is left out): the blurred model
// varies little from one bin to the next, and a pair's mean of P is a Welch value with twice
// the averages, so the scan costs half.
// For spectra of whole rides, ramp() holds the ramp-averaged m_k (WelchModel::ramp_mean) at every
// kRampStep-th speed (a ramp sweeps through speeds, so its comb is blurred anyway; packed like
// the rows of 1/m_k), and coarse_ramp() the same on the coarse copy's speeds and bin pairs (the
// coarse copy is small and stays in float); built on first use
// (WelchModel::kRampPoints model evaluations per point, the loads shared among the cores;
// bench/estimator_bench prints the time).
//
// Size and build time for the default car: bench/estimator_bench prints them. Immutable after construction (the lazy ramp part is built
// once under a lock); shareable between threads.

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "common/estimate/model_bank.hpp"
#include "common/estimate/packed_row.hpp"

namespace paxsense::estimate {

class SpeedTable {
 public:
  SpeedTable(std::shared_ptr<const ModelBank> bank, double v_lo_mps, double v_hi_mps, double max_phase_rad = 0.25,
             std::size_t load_stride = 1);

  const ModelBank& bank() const { return *bank_; }
  std::size_t speeds() const { return nv_; }
  std::size_t loads() const { return nn_; }
  std::size_t bins() const { return nb_; }
  // Speed i (ascending, m/s) and load j (passengers).
  double speed(std::size_t i) const { return 1.0 / (u_max_ - static_cast<double>(i) * du_); }
  double load(std::size_t j) const { return bank_->n_lo() + static_cast<double>(j * stride_) * bank_->n_step(); }
  // Fractional speed index of v (in slowness), clamped to the grid.
  double speed_index(double v) const;
  // Speed at a fractional index (linear in slowness).
  double speed_at(double index) const { return 1.0 / (u_max_ - index * du_); }
  // Rows of 1/m_k are padded with zeros to a multiple of kPad floats (row_stride()), so that
  // vector loops over them need no scalar tail.
  static constexpr std::size_t kPad = 8;
  std::size_t row_stride() const { return ns_; }
  PackedRow inv(std::size_t i, std::size_t j) const { return {&inv_[(j * nv_ + i) * ns_], inv_scale_[j]}; }
  double sum_log(std::size_t i, std::size_t j) const { return sum_log_[j * nv_ + i]; }
  const double* sum_log_at(std::size_t i, std::size_t j) const { return &sum_log_[j * nv_ + i]; }  // (for prefetching)
  // The coarse copy: coarse speed c is fine speed c·kCoarse; coarse bin k is fine bins 2k, 2k+1.
  // 16 (0.25 rad steps: ±4 rad of blur at the band's top); 32 loses the speed on some rides
  // (docs/accuracy.md).
  static constexpr std::size_t kCoarse = 16;
  std::size_t coarse_speeds() const { return nc_; }
  std::size_t coarse_bins() const { return cnb_; }
  std::size_t coarse_row_stride() const { return cns_; }
  const float* coarse_inv(std::size_t c, std::size_t j) const { return &coarse_inv_[(j * nc_ + c) * cns_]; }
  double coarse_sum_log(std::size_t c, std::size_t j) const { return coarse_sum_log_[j * nc_ + c]; }
  // Ramp-averaged m_k at cruise speed i (the nearest multiple of kRampStep), load j (built on the
  // first call), padded with zeros like the rows of 1/m_k; coarse_ramp() at the nearest coarse
  // speed, on the coarse copy's bin pairs.
  static constexpr std::size_t kRampStep = 8;
  static_assert(kCoarse % kRampStep == 0);
  std::size_t ramp_speeds() const { return (nv_ - 1) / kRampStep + 1; }
  // (Inline, with the built part's flag read before the once-only build is called: the search
  // asks for these rows at most of its grid points.)
  PackedRow ramp(std::size_t i, std::size_t j) const {
    if (!ramp_built_.load(std::memory_order_acquire)) build_ramp();
    const std::size_t nr = ramp_speeds();
    const std::size_t c = std::min(nr - 1, (i + kRampStep / 2) / kRampStep);
    return {&ramp_[(j * nr + c) * ns_], ramp_scale_[j]};
  }
  const float* coarse_ramp(std::size_t i, std::size_t j) const {
    if (!ramp_built_.load(std::memory_order_acquire)) build_ramp();
    const std::size_t c = std::min(nc_ - 1, (i + kCoarse / 2) / kCoarse);
    return &coarse_ramp_[(j * nc_ + c) * cns_];
  }
  // Bytes held, the ramp part included (as if built).
  std::size_t bytes() const;

 private:
  std::shared_ptr<const ModelBank> bank_;
  std::size_t nv_, nn_, nb_, ns_, stride_, nc_, cnb_ = 0, cns_ = 0;
  double u_max_, du_;
  std::vector<std::uint16_t> inv_;
  std::vector<float> inv_scale_;  // per load
  std::vector<double> sum_log_;
  std::vector<float> coarse_inv_;
  std::vector<double> coarse_sum_log_;
  void build_ramp() const;
  mutable std::once_flag ramp_once_;
  mutable std::atomic<bool> ramp_built_{false};  // set once build_ramp() has filled the part
  mutable std::vector<std::uint16_t> ramp_;
  mutable std::vector<float> ramp_scale_;  // per load
  mutable std::vector<float> coarse_ramp_;
};

// The load grid of the tables get_speed_table builds: −60 … 360 passengers in steps of 2, wider
// than the estimator's 0 … kMaxPassengers so that a calibrated car can be searched on its class's
// table (a car at n passengers as the class at a·n + b: Estimator, estimator.hpp); a negative load
// is the class car lighter by that many passengers' mass (ModelBank).
inline constexpr LoadGrid kTableLoads{-60, 2, 211};

// Shared, cached tables (thread-safe), one per bank key, speed range and phase step, on the bank
// with kTableLoads. The cache keeps the most recently used tables within a byte budget (default
// 1 GiB, fifteen tables of 69 MB: each car class and sensor position has its own, which its
// calibrated cars share, estimator.hpp); a table dropped from it is
// freed once no estimate uses it, and built again when next needed.
std::shared_ptr<const SpeedTable> get_speed_table(const CarClass& car, const BankKey& key, double v_lo_mps, double v_hi_mps,
                                                  double max_phase_rad = 0.25);
void set_speed_table_budget(std::size_t bytes);
std::size_t speed_table_cache_bytes();
// What the cache holds and has done since the process started: tables built (a count that
// keeps rising under steady traffic means the budget is too small for the fleet's classes and
// sensor positions) and dropped for the budget.
struct SpeedTableCacheStats {
  std::size_t bytes = 0, tables = 0;
  std::uint64_t builds = 0, evictions = 0;
};
SpeedTableCacheStats speed_table_cache_stats();

}  // namespace paxsense::estimate
