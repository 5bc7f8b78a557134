#include "common/vehicle/car_class.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string_view>
#include <utility>

namespace paxsense {
namespace embedded {
std::vector<std::pair<std::string_view, std::string_view>> car_class_files();
}

namespace {

using nlohmann::json;

const json& at(const json& j, const std::string& path, const char* key) {
  if (!j.is_object()) throw CarClassError("'" + path + "' must be an object");
  auto it = j.find(key);
  if (it == j.end()) throw CarClassError("missing key '" + (path.empty() ? "" : path + ".") + key + "'");
  return *it;
}

double num(const json& j, const std::string& path, const char* key, double lo, double hi, const char* unit) {
  const json& v = at(j, path, key);
  const std::string name = path + "." + key;
  if (!v.is_number()) throw CarClassError("'" + name + "' must be a number (" + unit + ")");
  double x = v.get<double>();
  if (!std::isfinite(x) || x < 0) throw CarClassError("'" + name + "' must be a non-negative number, got " + v.dump());
  if (x < lo || x > hi) {
    std::ostringstream os;
    os << "'" << name << "' = " << x << " " << unit << " is outside the plausible range " << lo << "-" << hi
       << " " << unit << " (check the unit)";
    throw CarClassError(os.str());
  }
  return x;
}

int integer(const json& j, const std::string& path, const char* key, int lo, int hi) {
  const json& v = at(j, path, key);
  if (!v.is_number_integer() || v.get<long>() < lo || v.get<long>() > hi)
    throw CarClassError("'" + path + "." + key + "' must be an integer in " + std::to_string(lo) + "-" + std::to_string(hi));
  return v.get<int>();
}

}  // namespace

CarClass car_class_from_json(const json& j) {
  CarClass c;
  const json& name = at(j, "", "name");
  if (!name.is_string() || name.get<std::string>().empty()) throw CarClassError("'name' must be a non-empty string");
  c.name = name.get<std::string>();
  if (j.contains("description") && j["description"].is_string()) c.description = j["description"].get<std::string>();
  const json& model = at(j, "", "model");
  if (model == "half_car") c.model = VehicleModel::kHalfCar;
  else if (model == "two_dof") c.model = VehicleModel::kTwoDof;
  else throw CarClassError("'model' must be \"half_car\" or \"two_dof\"");
  const bool half = c.model == VehicleModel::kHalfCar;

  const json& body = at(j, "", "carbody");
  c.carbody_mass_kg = num(body, "carbody", "mass_kg", 1e3, 2e5, "kg");
  const json& bogie = at(j, "", "bogie");
  c.bogie_mass_kg = num(bogie, "bogie", "mass_kg", 100, 2e4, "kg");
  if (half) {
    c.carbody_pitch_inertia_kgm2 = num(body, "carbody", "pitch_inertia_kgm2", 1e4, 1e8, "kg*m^2");
    c.carbody_length_m = num(body, "carbody", "length_m", 5, 50, "m");
    c.bending_stiffness_Nm2 = num(body, "carbody", "bending_stiffness_Nm2", 1e7, 1e12, "N*m^2");
    c.internal_damping_Nsm2 = num(body, "carbody", "internal_damping_Nsm2", 0, 1e9, "N*s*m^2");
    c.carbody_modes = integer(body, "carbody", "modes", 2, 12);
    c.bogie_pitch_inertia_kgm2 = num(bogie, "bogie", "pitch_inertia_kgm2", 10, 1e5, "kg*m^2");
    c.bogie_half_distance_m = num(bogie, "bogie", "half_distance_m", 1, 25, "m");
    c.half_wheelbase_m = num(bogie, "bogie", "half_wheelbase_m", 0.3, 3, "m");
    if (c.bogie_half_distance_m >= c.carbody_length_m / 2)
      throw CarClassError("'bogie.half_distance_m' must be less than half the carbody length");
    if (c.half_wheelbase_m >= c.bogie_half_distance_m)
      throw CarClassError("'bogie.half_wheelbase_m' must be less than 'bogie.half_distance_m'");
  }
  const json& prim = at(j, "", "primary");
  c.primary_stiffness_N_per_m = num(prim, "primary", "stiffness_N_per_m", 1e4, 1e8, "N/m");
  c.primary_damping_Ns_per_m = num(prim, "primary", "damping_Ns_per_m", 1e2, 1e6, "N*s/m");
  const json& sec = at(j, "", "secondary");
  const json& type = at(sec, "secondary", "type");
  if (type == "steel") c.secondary_type = SecondaryType::kSteel;
  else if (type == "air") c.secondary_type = SecondaryType::kAir;
  else throw CarClassError("'secondary.type' must be \"steel\" or \"air\"");
  c.secondary_stiffness_N_per_m = num(sec, "secondary", "stiffness_N_per_m", 1e4, 1e8, "N/m");
  c.secondary_damping_Ns_per_m = num(sec, "secondary", "damping_Ns_per_m", 1e2, 1e6, "N*s/m");
  const json& cap = at(j, "", "capacity");
  c.seated_capacity = integer(cap, "capacity", "seated", 0, 1000);
  c.standing_capacity = integer(cap, "capacity", "standing", 0, 2000);
  c.passenger_mass_kg = num(cap, "capacity", "passenger_mass_kg", 30, 150, "kg");
  if (c.rated_capacity() == 0) throw CarClassError("'capacity': seated + standing must be > 0");
  return c;
}

json car_class_to_json(const CarClass& c) {
  const bool half = c.model == VehicleModel::kHalfCar;
  json body{{"mass_kg", c.carbody_mass_kg}};
  json bogie{{"mass_kg", c.bogie_mass_kg}};
  if (half) {
    body["pitch_inertia_kgm2"] = c.carbody_pitch_inertia_kgm2;
    body["length_m"] = c.carbody_length_m;
    body["bending_stiffness_Nm2"] = c.bending_stiffness_Nm2;
    body["internal_damping_Nsm2"] = c.internal_damping_Nsm2;
    body["modes"] = c.carbody_modes;
    bogie["pitch_inertia_kgm2"] = c.bogie_pitch_inertia_kgm2;
    bogie["half_distance_m"] = c.bogie_half_distance_m;
    bogie["half_wheelbase_m"] = c.half_wheelbase_m;
  }
  return json{{"name", c.name},
              {"description", c.description},
              {"model", half ? "half_car" : "two_dof"},
              {"carbody", body},
              {"bogie", bogie},
              {"primary", {{"stiffness_N_per_m", c.primary_stiffness_N_per_m}, {"damping_Ns_per_m", c.primary_damping_Ns_per_m}}},
              {"secondary",
               {{"type", c.secondary_type == SecondaryType::kAir ? "air" : "steel"},
                {"stiffness_N_per_m", c.secondary_stiffness_N_per_m},
                {"damping_Ns_per_m", c.secondary_damping_Ns_per_m}}},
              {"capacity", {{"seated", c.seated_capacity}, {"standing", c.standing_capacity}, {"passenger_mass_kg", c.passenger_mass_kg}}}};
}

CarClass parse_car_class(const std::string& text, const std::string& where) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw CarClassError(where + ": not valid JSON: " + e.what());
  }
  try {
    return car_class_from_json(j);
  } catch (const CarClassError& e) {
    throw CarClassError(where + ": " + e.what());
  }
}

CarClass load_car_class_file(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw CarClassError("cannot open car class file '" + path + "'");
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_car_class(ss.str(), path);
}

std::vector<std::string> builtin_car_class_names() {
  std::vector<std::string> out;
  for (auto& [file, text] : embedded::car_class_files()) out.emplace_back(file.substr(0, file.size() - 5));
  return out;
}

CarClass builtin_car_class(const std::string& name) {
  for (auto& [file, text] : embedded::car_class_files())
    if (file.substr(0, file.size() - 5) == name) return parse_car_class(std::string(text), std::string(file));
  throw CarClassError("unknown car class '" + name + "'");
}

CarClass resolve_car_class(const std::string& name_or_path) {
  for (const auto& n : builtin_car_class_names())
    if (n == name_or_path) return builtin_car_class(n);
  return load_car_class_file(name_or_path);
}

}  // namespace paxsense
