#include "common/estimate/search_terms.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <utility>
#include <vector>

using namespace paxsense;
using namespace paxsense::estimate;
using Modes = std::vector<std::pair<double, double>>;

namespace {
Estimate at(double n, double low, double high) {
  Estimate e;
  e.passengers = n, e.passengers_low = low, e.passengers_high = high;
  return e;
}
}  // namespace

TEST_CASE("the point estimate is averaged over the speed modes by their tempered likelihood", "[estimator][modes]") {
  SECTION("modes far behind the estimate's own change nothing") {
    Estimate e = at(80, 60, 100);
    detail::average_over_modes({{100.0, 80.0}, {160.0, 20.0}, {140.0, 200.0}}, 100.0, 1.4, &e);
    CHECK(e.passengers == Approx(80).margin(1e-9));
  }
  SECTION("a mode as likely as the estimate's own takes it halfway") {
    Estimate e = at(80, 20, 160);
    detail::average_over_modes({{100.0, 80.0}, {100.0, 120.0}}, 100.0, 1.4, &e);
    CHECK(e.passengers == Approx(100));
  }
  SECTION("its weight is the likelihood ratio tempered by the variance inflation") {
    const double dv = 2.0, f = 1.6, w = std::exp(-dv / f);
    Estimate e = at(80, 20, 160);
    detail::average_over_modes({{100.0 + dv, 120.0}}, 100.0, f, &e);
    CHECK(e.passengers == Approx((80 + w * 120) / (1 + w)));
    Estimate untempered = at(80, 20, 160);
    detail::average_over_modes({{100.0 + dv, 120.0}}, 100.0, 1.0, &untempered);
    CHECK(untempered.passengers < e.passengers);
  }
  SECTION("a mode within a few passengers is the estimate's own, and the mean stays in the interval") {
    Estimate e = at(80, 70, 90);
    detail::average_over_modes({{99.0, 82.0}}, 100.0, 1.4, &e);
    CHECK(e.passengers == Approx(80).margin(1e-9));
    detail::average_over_modes({{100.0, 200.0}}, 100.0, 1.4, &e);
    CHECK(e.passengers == Approx(90));
  }
}
