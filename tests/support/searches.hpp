#pragma once
// Test support: the shipped table search and the exact search (the reference) for one car class,
// for tests that compare the two.

#include "common/estimate/estimator.hpp"
#include "common/vehicle/car_class.hpp"

namespace paxsense::testing {

struct Searches {
  explicit Searches(const CarClass& car) : table(car), exact(car, exact_options()) {}
  static estimate::EstimatorOptions exact_options() {
    estimate::EstimatorOptions o;
    o.search = estimate::EstimatorOptions::Search::kExact;
    return o;
  }
  const estimate::Estimator table, exact;
};

}  // namespace paxsense::testing
