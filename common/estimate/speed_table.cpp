#include "common/estimate/speed_table.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <future>
#include <map>
#include <numbers>
#include <stdexcept>
#include <thread>
#include <tuple>

#include "common/estimate/welch_model.hpp"

namespace paxsense::estimate {
namespace {

// part(begin, end) over [0, n) split among the cores (at most 8), this thread taking the first share.
template <class Part>
void on_cores(std::size_t n, Part&& part) {
  const std::size_t parts = std::clamp<std::size_t>(std::thread::hardware_concurrency(), 1, 8);
  std::vector<std::future<void>> running;
  for (std::size_t p = 1; p < parts; ++p) running.push_back(std::async(std::launch::async, [&part, n, p, parts] { part(n * p / parts, n * (p + 1) / parts); }));
  part(0, n / parts);
  for (auto& f : running) f.get();
}

}  // namespace

SpeedTable::SpeedTable(std::shared_ptr<const ModelBank> bank, double v_lo, double v_hi, double max_phase_rad, std::size_t load_stride)
    : bank_(std::move(bank)), stride_(load_stride) {
  if (!(v_lo > 0) || !(v_hi > v_lo) || !(max_phase_rad > 0) || load_stride == 0)
    throw std::invalid_argument("speed table: bad speed range, phase step or load stride");
  double dx_lo = 0, dx_hi = 0;
  for (int w = 0; w < 4; ++w) dx_lo = std::min(dx_lo, bank_->wheel_offset(w)), dx_hi = std::max(dx_hi, bank_->wheel_offset(w));
  const double f_top = bank_->fine_f(bank_->fine_size() - 1);
  const double du_max = max_phase_rad / (2 * std::numbers::pi * f_top * std::max(dx_hi - dx_lo, 1e-3));
  u_max_ = 1.0 / v_lo;
  const double span = 1.0 / v_lo - 1.0 / v_hi;
  nv_ = static_cast<std::size_t>(std::ceil(span / du_max)) + 1;
  du_ = span / static_cast<double>(nv_ - 1);
  nn_ = (bank_->grid_size() - 1) / stride_ + 1;
  nb_ = bank_->bin_hi() - bank_->bin_lo() + 1;
  if (nb_ < 2) throw std::invalid_argument("speed table: the estimator band holds fewer than two bins");
  ns_ = (nb_ + kPad - 1) / kPad * kPad;
  // Each load's rows made in float, then packed at the scale their largest entry sets
  // (packed_row.hpp); Σ ln m_k from the packed entries, so that each row's likelihood is that of
  // the row as stored. The loads split among the cores, as in build_ramp().
  inv_.assign(nn_ * nv_ * ns_, 0);
  inv_scale_.resize(nn_);
  sum_log_.resize(nn_ * nv_);
  on_cores(nn_, [&](std::size_t j_begin, std::size_t j_end) {
    WelchModel model(*bank_);
    std::vector<float> rows(nv_ * ns_, 0.0f);
    for (std::size_t j = j_begin; j < j_end; ++j) {
      for (std::size_t i = 0; i < nv_; ++i) {
        const auto& m = model.at(load(j), speed(i));
        for (std::size_t b = 0; b < nb_; ++b) rows[i * ns_ + b] = static_cast<float>(1.0 / std::max(m[b], 1e-30));
      }
      inv_scale_[j] = pack_entries(rows.data(), rows.size(), &inv_[j * nv_ * ns_]);
      for (std::size_t i = 0; i < nv_; ++i) {
        const PackedRow x = inv(i, j);
        double sl = 0;
        for (std::size_t b = 0; b < nb_; ++b) sl -= std::log(static_cast<double>(x[b]));
        sum_log_[j * nv_ + i] = sl;
      }
    }
  });
  nc_ = (nv_ - 1) / kCoarse + 1;
  cnb_ = nb_ / 2;
  cns_ = (cnb_ + kPad - 1) / kPad * kPad;
  coarse_inv_.assign(nn_ * nc_ * cns_, 0.0f);
  coarse_sum_log_.resize(nn_ * nc_);
  std::vector<double> acc(nb_);
  const long C = static_cast<long>(kCoarse);
  for (std::size_t j = 0; j < nn_; ++j)
    for (std::size_t c = 0; c < nc_; ++c) {
      std::fill(acc.begin(), acc.end(), 0.0);
      double wsum = 0;
      for (long d = -C + 1; d < C; ++d) {
        const long i = static_cast<long>(c) * C + d;
        if (i < 0 || i >= static_cast<long>(nv_)) continue;
        const double w = static_cast<double>(C - std::labs(d));
        const PackedRow x = inv(static_cast<std::size_t>(i), j);
        for (std::size_t b = 0; b < nb_; ++b) acc[b] += w / static_cast<double>(x[b]);
        wsum += w;
      }
      float* out = &coarse_inv_[(j * nc_ + c) * cns_];
      double sl = 0;
      for (std::size_t k = 0; k < cnb_; ++k) {
        const double mb = 0.5 * (acc[2 * k] + acc[2 * k + 1]) / wsum;
        out[k] = static_cast<float>(1.0 / mb);
        sl += std::log(mb);
      }
      coarse_sum_log_[j * nc_ + c] = sl;
    }
}

double SpeedTable::speed_index(double v) const {
  return std::clamp((u_max_ - 1.0 / v) / du_, 0.0, static_cast<double>(nv_ - 1));
}

void SpeedTable::build_ramp() const {
  std::call_once(ramp_once_, [this] {
    const std::size_t nr = ramp_speeds();
    std::vector<std::uint16_t> r(nn_ * nr * ns_, 0);
    std::vector<float> scales(nn_), rc(nn_ * nc_ * cns_, 0.0f);
    // The loads split among the cores (each part its own WelchModel, each writing its own rows):
    // a few seconds on one core, and a whole-ride upload waits for it. Each load's rows packed
    // at their own scale, as in the constructor.
    auto part = [&](std::size_t j_begin, std::size_t j_end) {
      WelchModel model(*bank_);
      std::vector<float> rows(nr * ns_, 0.0f);
      for (std::size_t jj = j_begin; jj < j_end; ++jj) {
        for (std::size_t c = 0; c < nr; ++c) {
          const auto& m = model.ramp_mean(load(jj), speed(c * kRampStep));
          std::copy(m.begin(), m.end(), &rows[c * ns_]);
          if ((c * kRampStep) % kCoarse == 0)
            for (std::size_t k = 0; k < cnb_; ++k)
              rc[(jj * nc_ + c * kRampStep / kCoarse) * cns_ + k] = static_cast<float>(0.5 * (m[2 * k] + m[2 * k + 1]));
        }
        scales[jj] = pack_entries(rows.data(), rows.size(), &r[jj * nr * ns_]);
      }
    };
    on_cores(nn_, part);
    ramp_ = std::move(r);
    ramp_scale_ = std::move(scales);
    coarse_ramp_ = std::move(rc);
    ramp_built_.store(true, std::memory_order_release);
  });
}

std::size_t SpeedTable::bytes() const {
  return (inv_.size() + nn_ * ramp_speeds() * ns_) * sizeof(std::uint16_t) + (coarse_inv_.size() + nn_ * nc_ * cns_ + 2 * nn_) * sizeof(float) +
         (sum_log_.size() + coarse_sum_log_.size()) * sizeof(double);
}

namespace {
struct TableCache {
  std::mutex mu;
  std::size_t budget = std::size_t{1} << 30;
  std::size_t bytes = 0;
  std::uint64_t tick = 0, builds = 0, evictions = 0;
  struct Entry {
    std::shared_future<std::shared_ptr<const SpeedTable>> table;  // ready once built
    std::size_t bytes;                                             // 0 while building
    std::uint64_t used;
  };
  std::map<std::tuple<BankKey, double, double, double>, Entry> entries;
  // Drops least recently used built tables until the cache fits its budget (the newest stays).
  void trim() {
    while (bytes > budget) {
      auto lru = entries.end();
      for (auto it = entries.begin(); it != entries.end(); ++it)
        if (it->second.bytes > 0 && it->second.used != tick && (lru == entries.end() || it->second.used < lru->second.used)) lru = it;
      if (lru == entries.end()) return;
      bytes -= lru->second.bytes;
      entries.erase(lru);
      ++evictions;
    }
  }
};
TableCache& cache() {
  static TableCache c;
  return c;
}
}  // namespace

void set_speed_table_budget(std::size_t bytes) {
  auto& c = cache();
  std::lock_guard l(c.mu);
  c.budget = bytes;
  c.trim();
}

std::size_t speed_table_cache_bytes() {
  auto& c = cache();
  std::lock_guard l(c.mu);
  return c.bytes;
}

SpeedTableCacheStats speed_table_cache_stats() {
  auto& c = cache();
  std::lock_guard l(c.mu);
  SpeedTableCacheStats s{c.bytes, 0, c.builds, c.evictions};
  for (const auto& [k, e] : c.entries) s.tables += e.bytes > 0;
  return s;
}

std::shared_ptr<const SpeedTable> get_speed_table(const CarClass& car, const BankKey& key, double v_lo, double v_hi, double max_phase_rad) {
  auto& c = cache();
  auto k = std::make_tuple(key, v_lo, v_hi, max_phase_rad);
  std::promise<std::shared_ptr<const SpeedTable>> promise;
  {
    std::unique_lock l(c.mu);
    auto it = c.entries.find(k);
    if (it != c.entries.end()) {
      it->second.used = ++c.tick;
      auto f = it->second.table;
      l.unlock();
      return f.get();  // waits while another thread builds it (about a second)
    }
    c.entries.emplace(k, TableCache::Entry{promise.get_future().share(), 0, ++c.tick});
  }
  // Built outside the lock, once: requests for the same table meanwhile wait on the entry.
  std::shared_ptr<const SpeedTable> table;
  try {
    table = std::make_shared<const SpeedTable>(get_model_bank(car, key, kTableLoads), v_lo, v_hi, max_phase_rad);
  } catch (...) {
    promise.set_exception(std::current_exception());
    std::lock_guard l(c.mu);
    c.entries.erase(k);
    throw;
  }
  promise.set_value(table);
  std::lock_guard l(c.mu);
  ++c.builds;
  auto it = c.entries.find(k);
  if (it != c.entries.end() && it->second.bytes == 0) {
    it->second.bytes = table->bytes();
    it->second.used = ++c.tick;
    c.bytes += table->bytes();
    c.trim();
  }
  return table;
}

}  // namespace paxsense::estimate
