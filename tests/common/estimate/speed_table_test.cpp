#include "common/estimate/speed_table.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "common/estimate/estimator.hpp"
#include "common/estimate/welch_model.hpp"

using namespace paxsense;

namespace {
estimate::BankKey key_for(const CarClass& car, double x) {
  PsdSummary s;
  s.fs_hz = 100;
  s.nperseg = 1024;
  s.position_m = x;
  return estimate::bank_key(car, s, estimate::EstimatorOptions{});
}
CarClass steel_for_narrow_band() { return builtin_car_class("metro-zhou2009"); }
}  // namespace

TEST_CASE("speed table holds the model on a grid uniform in slowness", "[estimate]") {
  const CarClass car = builtin_car_class("metro-zhou2009");
  // A small load grid keeps the test quick: 0, 20, 40 passengers.
  const auto key = key_for(car, 0.0);
  auto bank = std::make_shared<const estimate::ModelBank>(car, key, 0.0, 20.0, 3);
  const double phase = 0.5;
  const estimate::SpeedTable t(bank, 20 / 3.6, 110 / 3.6, phase);
  REQUIRE(t.loads() == 3);
  CHECK(t.speed(0) == Approx(20 / 3.6));
  CHECK(t.speed(t.speeds() - 1) == Approx(110 / 3.6));
  CHECK(t.load(2) == Approx(40));
  // Neighbouring speeds move the widest wheel pair's phase at the top frequency by ≤ phase.
  double dx = 0;
  for (int w = 0; w < 4; ++w) dx = std::max(dx, std::fabs(bank->wheel_offset(w)));
  const double f_top = bank->fine_f(bank->fine_size() - 1);
  for (std::size_t i = 0; i + 1 < t.speeds(); i += 97) {
    const double dphi = 2 * std::numbers::pi * f_top * dx * (1 / t.speed(i) - 1 / t.speed(i + 1));
    CHECK(dphi <= phase * 1.0001);
    CHECK(dphi >= phase * 0.9);
  }
  CHECK(t.speed_index(t.speed(17)) == Approx(17));
  // Entries are the model itself, packed (packed_row.hpp: 2^-11 relative, and float rounding);
  // Σ ln m is that of the entries as packed, within the packing of the model's.
  estimate::WelchModel model(*bank);
  const double packing = std::ldexp(1.0, -11) + 1e-6;
  for (std::size_t i : {std::size_t{0}, t.speeds() / 3, t.speeds() - 1})
    for (std::size_t j : {std::size_t{0}, std::size_t{2}}) {
      const auto& m = model.at(t.load(j), t.speed(i));
      double sl = 0, sl_packed = 0;
      for (std::size_t b = 0; b < t.bins(); ++b) {
        CHECK(std::fabs(t.inv(i, j)[b] * m[b] - 1.0) <= packing);
        sl += std::log(m[b]);
        sl_packed -= std::log(static_cast<double>(t.inv(i, j)[b]));
      }
      CHECK(t.sum_log(i, j) == Approx(sl_packed).epsilon(1e-12));
      CHECK(std::fabs(t.sum_log(i, j) - sl) <= static_cast<double>(t.bins()) * packing);
      for (std::size_t b = t.bins(); b < t.row_stride(); ++b) CHECK(t.inv(i, j).v[b] == 0);  // padding
    }
  // The coarse copy: every kCoarse-th speed, the comb blurred by averaging neighbours, on pairs
  // of bins (m averaged over bins 2k, 2k + 1), padded with zeros.
  const std::size_t C = estimate::SpeedTable::kCoarse;
  CHECK(t.coarse_speeds() == (t.speeds() - 1) / C + 1);
  CHECK(t.coarse_bins() == t.bins() / 2);
  CHECK(t.coarse_row_stride() % estimate::SpeedTable::kPad == 0);
  CHECK(t.coarse_row_stride() >= t.coarse_bins());
  const std::size_t c = 5;
  double num = 0, wsum = 0, sl_c = 0;
  const std::size_t b = t.bins() / 2;
  const std::size_t k = b / 2;
  for (long d = -static_cast<long>(C) + 1; d < static_cast<long>(C); ++d) {
    const double w = static_cast<double>(static_cast<long>(C) - std::labs(d));
    const auto i = static_cast<std::size_t>(static_cast<long>(c * C) + d);
    num += w * 0.5 * (1.0 / t.inv(i, 1)[2 * k] + 1.0 / t.inv(i, 1)[2 * k + 1]);
    wsum += w;
  }
  CHECK(1.0 / t.coarse_inv(c, 1)[k] == Approx(num / wsum).epsilon(1e-5));
  for (std::size_t kk = 0; kk < t.coarse_bins(); ++kk) sl_c -= std::log(static_cast<double>(t.coarse_inv(c, 1)[kk]));
  CHECK(t.coarse_sum_log(c, 1) == Approx(sl_c).epsilon(1e-6));
  for (std::size_t kk = t.coarse_bins(); kk < t.coarse_row_stride(); ++kk) CHECK(t.coarse_inv(c, 1)[kk] == 0.0f);
  // The ramp part: the mean of the model at the six ramp speeds of the nearest coarse speed.
  const auto& r = model.ramp_mean(t.load(1), t.speed(c * C));
  CHECK(std::fabs(t.ramp(c * C + 1, 1)[b] / r[b] - 1.0) <= packing);
  CHECK(t.coarse_ramp(c * C + 1, 1)[k] == Approx(0.5 * (r[2 * k] + r[2 * k + 1])).epsilon(1e-6));
  CHECK(t.ramp(c * C, 1)[t.row_stride() - 1] == 0.0f);  // padded like the rows of 1/m
  CHECK_THROWS_AS(estimate::SpeedTable(bank, 30 / 3.6, 20 / 3.6), std::invalid_argument);
  // A band of one bin has no bin pairs for the coarse copy: refused, not scanned over nothing.
  estimate::BankKey narrow = key_for(steel_for_narrow_band(), 0.0);
  narrow.band_low_hz = 10.0;
  narrow.band_high_hz = 10.1;  // bin 103 (10.06 Hz) only
  const auto one_bin = estimate::get_model_bank(steel_for_narrow_band(), narrow);
  REQUIRE(one_bin->bin_hi() == one_bin->bin_lo());
  CHECK_THROWS_AS(estimate::SpeedTable(one_bin, 30 / 3.6, 40 / 3.6), std::invalid_argument);
}

TEST_CASE("speed table cache keeps within its byte budget", "[estimate]") {
  const CarClass steel = builtin_car_class("metro-zhou2009");
  estimate::set_speed_table_budget(1);  // below one table: only the newest stays
  const auto a = estimate::get_speed_table(steel, key_for(steel, 0.0), 60 / 3.6, 70 / 3.6);
  const auto b = estimate::get_speed_table(steel, key_for(steel, 8.75), 60 / 3.6, 70 / 3.6);
  CHECK(estimate::speed_table_cache_bytes() == b->bytes());
  // The dropped table still serves its holder, and is built again on request.
  CHECK(a->speeds() > 1);
  const auto a2 = estimate::get_speed_table(steel, key_for(steel, 0.0), 60 / 3.6, 70 / 3.6);
  CHECK(a2 != a);
  CHECK(estimate::speed_table_cache_bytes() == a2->bytes());
  // Within budget, a repeated request is the same table.
  estimate::set_speed_table_budget(std::size_t{1} << 30);
  CHECK(estimate::get_speed_table(steel, key_for(steel, 0.0), 60 / 3.6, 70 / 3.6) == a2);
}
