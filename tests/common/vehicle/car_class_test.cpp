#include "common/vehicle/car_class.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

using namespace paxsense;

namespace {
std::string error_of(const nlohmann::json& j) {
  try {
    car_class_from_json(j);
  } catch (const CarClassError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("shipped car classes load with the report's parameters", "[car_class]") {
  const CarClass c = builtin_car_class("metro-zhou2009");
  CHECK(c.model == VehicleModel::kHalfCar);
  CHECK(c.carbody_mass_kg == 28000);
  CHECK(c.carbody_pitch_inertia_kgm2 == 1.3e6);
  CHECK(c.bending_stiffness_Nm2 == 4.987e9);
  CHECK(c.internal_damping_Nsm2 == 1.936e6);
  CHECK(c.carbody_length_m == 24.5);
  CHECK(c.bogie_mass_kg == 2500);
  CHECK(c.bogie_half_distance_m == 8.75);
  CHECK(c.half_wheelbase_m == 1.25);
  CHECK(c.primary_damping_Ns_per_m == 30e3);
  CHECK(c.secondary_stiffness_N_per_m == 0.5e6);
  CHECK(c.passenger_mass_kg == 70);
  CHECK(c.carbody_modes == 6);
  const CarClass t = builtin_car_class("two-dof-report");
  CHECK(t.model == VehicleModel::kTwoDof);
  CHECK(t.carbody_mass_kg == 38000);
  CHECK(t.primary_stiffness_N_per_m == 0.78e6);
  CHECK(builtin_car_class("metro-zhou2009-air").secondary_type == SecondaryType::kAir);
  CHECK_THROWS_AS(builtin_car_class("nope"), CarClassError);
}

TEST_CASE("car class files are validated with errors naming the key", "[car_class]") {
  nlohmann::json good = car_class_to_json(builtin_car_class("metro-zhou2009"));
  CHECK(error_of(good).empty());
  auto j = good;
  j["carbody"].erase("mass_kg");
  CHECK(error_of(j).find("missing key 'carbody.mass_kg'") != std::string::npos);
  j = good;
  j["bogie"]["mass_kg"] = -5;
  CHECK(error_of(j).find("'bogie.mass_kg' must be a non-negative number") != std::string::npos);
  j = good;
  j["primary"]["damping_Ns_per_m"] = 30e6;  // the report's typo
  CHECK(error_of(j).find("check the unit") != std::string::npos);
  j = good;
  j["carbody"]["length_m"] = "24.5";
  CHECK(error_of(j).find("must be a number") != std::string::npos);
  j = good;
  j["secondary"]["type"] = "rubber";
  CHECK(error_of(j).find("secondary.type") != std::string::npos);
  j = good;
  j["bogie"]["half_distance_m"] = 13;
  CHECK(error_of(j).find("half the carbody length") != std::string::npos);
  CHECK_THROWS_AS(parse_car_class("{", "x.json"), CarClassError);
}
