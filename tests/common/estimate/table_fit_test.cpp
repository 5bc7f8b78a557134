#include "common/estimate/table_fit.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <optional>

#include "common/estimate/estimator.hpp"
#include "support/simulated_ride.hpp"

using namespace paxsense;

TEST_CASE("a scan restarted at a point already evaluated goes on from that point's own level", "[estimate]") {
  // TableFit::restart reads nothing where its first point is kept: the scan's first approx()
  // there gives the kept value and leaves the level where that point's fit ended it, whatever
  // the fit visited in between, as a restart that read the row would have before it.
  const CarClass car = builtin_car_class("metro-zhou2009");
  const PsdSummary s = testing::simulated_ride_summary(car, {1800, 4, 77, 60.0, 40}, 0.0, 177);
  REQUIRE(s.cruise_only);
  // A small load grid keeps the test quick: 0, 20, …, 80 passengers.
  auto bank = std::make_shared<const estimate::ModelBank>(car, estimate::bank_key(car, s, estimate::EstimatorOptions{}), 0.0, 20.0, 5);
  const estimate::SpeedTable t(bank, 20 / 3.6, 110 / 3.6, 0.5);
  const double noise = 1e-9;
  const std::size_t i = t.speeds() / 2, j = 2, i2 = t.speeds() / 5, j2 = 4;
  double v = 0, la = 0, w = 0, la_w = 0;
  {
    estimate::detail::TableFit fit(t, s, noise, std::nullopt, 1.0, std::nullopt);
    fit.restart(i, j);
    v = fit.approx(i, j), la = fit.log_level();
    fit.restart(i2, j2);
    w = fit.approx(i2, j2), la_w = fit.log_level();
    REQUIRE(la_w != la);  // the second point's fit moved the level
    fit.restart(i, j);
    CHECK(fit.approx(i, j) == v);
    CHECK(fit.log_level() == la);
    // A point not kept yet is restarted from its own row: the level leaves the kept one's.
    fit.restart(i2 + 1, j2);
    const double u = fit.approx(i2 + 1, j2);
    CHECK(std::isfinite(u));
    CHECK(fit.log_level() != la);
  }
  {
    // A fit that evaluates the second point first, from a restart there, gives it the same value
    // and level: what was evaluated before does not change a point's fit.
    estimate::detail::TableFit fresh(t, s, noise, std::nullopt, 1.0, std::nullopt);
    fresh.restart(i2, j2);
    CHECK(fresh.approx(i2, j2) == w);
    CHECK(fresh.log_level() == la_w);
  }
}
