#pragma once
// Car class: every physical parameter of a kind of car, loaded from a JSON data file.
//
// Shipped classes live in data/car_classes/ and are also compiled into the binaries
// (builtin_car_class). Files are validated on load: a missing key, a wrong type, a negative mass
// or a value outside the physically plausible range for its unit (e.g. a primary damper of
// 30e6 N·s/m, a thousand times too large) throws CarClassError naming the key.
//
// SI units throughout; the unit is part of each key name in the file.

#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace paxsense {

class CarClassError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class VehicleModel { kHalfCar, kTwoDof };
enum class SecondaryType { kSteel, kAir };

struct CarClass {
  std::string name;
  std::string description;
  VehicleModel model = VehicleModel::kHalfCar;
  // carbody
  double carbody_mass_kg = 0;
  double carbody_pitch_inertia_kgm2 = 0;  // half_car
  double carbody_length_m = 0;            // half_car
  double bending_stiffness_Nm2 = 0;       // EI, half_car
  double internal_damping_Nsm2 = 0;       // μI, half_car
  int carbody_modes = 6;                  // bounce, pitch and modes − 2 flexible modes
  // bogie
  double bogie_mass_kg = 0;
  double bogie_pitch_inertia_kgm2 = 0;    // half_car
  double bogie_half_distance_m = 0;       // half_car: body centre to bogie centre
  double half_wheelbase_m = 0;            // half_car
  // suspensions (per bogie for the half car; per quarter car for two_dof)
  double primary_stiffness_N_per_m = 0;
  double primary_damping_Ns_per_m = 0;
  SecondaryType secondary_type = SecondaryType::kSteel;
  double secondary_stiffness_N_per_m = 0;  // at the empty car, for air springs
  double secondary_damping_Ns_per_m = 0;
  // capacity
  int seated_capacity = 0;
  int standing_capacity = 0;
  double passenger_mass_kg = 70.0;

  int rated_capacity() const { return seated_capacity + standing_capacity; }
};

CarClass car_class_from_json(const nlohmann::json& j);
nlohmann::json car_class_to_json(const CarClass& c);
// Parses text (a file's contents). `where` names it in error messages.
CarClass parse_car_class(const std::string& text, const std::string& where);
CarClass load_car_class_file(const std::string& path);
// A class shipped with paxsense, by name; throws CarClassError for an unknown name.
CarClass builtin_car_class(const std::string& name);
std::vector<std::string> builtin_car_class_names();
// The default class: "metro-zhou2009".
inline const char* kDefaultCarClass = "metro-zhou2009";
// A name of a builtin class or a path to a file.
CarClass resolve_car_class(const std::string& name_or_path);

}  // namespace paxsense
