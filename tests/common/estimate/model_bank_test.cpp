#include "common/estimate/model_bank.hpp"

#include <catch2/catch.hpp>
#include <complex>
#include <nlohmann/json.hpp>

#include "common/estimate/estimator.hpp"

using namespace paxsense;

namespace {
estimate::BankKey key_for(const CarClass& car) {
  estimate::BankKey k;
  k.car_class_json = car_class_to_json(car).dump();
  return k;
}
// The largest relative difference between two banks' responses at loads na and nb.
double max_rel_diff(const estimate::ModelBank& a, double na, const estimate::ModelBank& b, double nb) {
  REQUIRE(a.fine_size() == b.fine_size());
  double worst = 0;
  for (std::size_t j = 0; j < a.fine_size(); ++j) {
    std::complex<double> ha[4], hb[4];
    a.responses(na, j, ha);
    b.responses(nb, j, hb);
    for (int k = 0; k < 4; ++k) worst = std::max(worst, std::abs(ha[k] - hb[k]) / std::max(std::abs(hb[k]), 1e-12));
  }
  return worst;
}
}  // namespace

TEST_CASE("a bank's negative loads are the car lighter by that many passengers", "[estimate]") {
  for (const char* name : {"metro-zhou2009", "metro-zhou2009-air"}) {
    INFO(name);
    const CarClass car = builtin_car_class(name);
    const estimate::ModelBank wide(car, key_for(car), -20, 2, 21);  // −20 … 20
    const estimate::ModelBank plain(car, key_for(car), 0, 2, 11);   // 0 … 20
    // The same model where the two grids overlap.
    CHECK(max_rel_diff(wide, 0, plain, 0) < 1e-12);
    CHECK(max_rel_diff(wide, 14, plain, 14) < 1e-12);
    // −10 passengers: the car 700 kg lighter, empty; its pitch inertia less by the passengers'
    // share and, on air springs, the spring rate following the mass as it does with passengers.
    CarClass lighter = car;
    const double dm = -10 * car.passenger_mass_kg;
    lighter.carbody_mass_kg += dm;
    lighter.carbody_pitch_inertia_kgm2 += dm * car.carbody_length_m * car.carbody_length_m / 12;
    if (car.secondary_type == SecondaryType::kAir) lighter.secondary_stiffness_N_per_m *= lighter.carbody_mass_kg / car.carbody_mass_kg;
    const estimate::ModelBank light(lighter, key_for(lighter), 0, 2, 2);
    CHECK(max_rel_diff(wide, -10, light, 0) < 1e-9);
    // And it differs from the empty car (the test would pass on a clamped grid otherwise).
    CHECK(max_rel_diff(wide, -10, plain, 0) > 1e-3);
  }
}

TEST_CASE("a bank refuses a load grid below a third of the carbody mass", "[estimate]") {
  const CarClass car = builtin_car_class("metro-zhou2009");
  const double too_low = -car.carbody_mass_kg / 3 / car.passenger_mass_kg - 2;
  CHECK_THROWS_AS(estimate::ModelBank(car, key_for(car), too_low, 2, 3), std::invalid_argument);
  CHECK_THROWS_AS(estimate::ModelBank(car, key_for(car), 0, 0, 3), std::invalid_argument);
  CHECK_THROWS_AS(estimate::ModelBank(car, key_for(car), 0, 2, 1), std::invalid_argument);
}
