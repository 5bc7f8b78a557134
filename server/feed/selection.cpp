#include "server/feed/selection.hpp"

#include "common/summary/summary.hpp"

namespace paxsense::server {

using nlohmann::json;

namespace {
constexpr std::size_t kMaxTrains = 200;

bool resolve(Store& store, bool all, std::vector<std::string> trains, const std::string& line, int next, Selection* out,
             SelectionError* err) {
  out->all = all;
  out->trains.clear();
  if (all) {
    for (const auto& t : store.trains()) out->trains.push_back(t.train_id);
    out->describe = {{"all", true}};
    return true;
  }
  if (!line.empty()) {
    if (!valid_id(line)) return *err = {400, "bad_selection", "'line' must be a line id"}, false;
    auto l = store.line(line);
    if (!l) return *err = {404, "unknown_line", "no line '" + line + "'"}, false;
    trains = l->trains;
    if (next > 0 && trains.size() > static_cast<std::size_t>(next)) trains.resize(static_cast<std::size_t>(next));
    out->describe = {{"line", line}};
    if (next > 0) out->describe["next"] = next;
  } else {
    out->describe = {{"trains", trains}};
  }
  if (trains.size() > kMaxTrains) return *err = {400, "bad_selection", "at most 200 trains per client"}, false;
  for (const auto& t : trains) {
    if (!valid_id(t)) return *err = {400, "bad_selection", "'" + t.substr(0, 40) + "' is not a train id"}, false;
    if (!store.train(t)) return *err = {404, "unknown_train", "no train '" + t + "'"}, false;
  }
  out->trains = std::move(trains);
  return true;
}

std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> v;
  std::size_t a = 0;
  while (a <= s.size()) {
    const std::size_t b = std::min(s.find(',', a), s.size());
    if (b > a) v.push_back(s.substr(a, b - a));
    a = b + 1;
  }
  return v;
}

bool parse_next(const std::string& s, int* next, SelectionError* err) {
  if (s.empty()) return true;
  if (s.size() > 3 || s.find_first_not_of("0123456789") != std::string::npos || std::stoi(s) < 1)
    return *err = {400, "bad_selection", "'next' must be a number 1-999"}, false;
  *next = std::stoi(s);
  return true;
}
}  // namespace

bool selection_from_query(Store& store, const std::map<std::string, std::string>& q, Selection* out, SelectionError* err, bool* none) {
  auto get = [&](const char* k) {
    auto it = q.find(k);
    return it == q.end() ? std::string() : it->second;
  };
  const std::string trains = !get("train").empty() ? get("train") : get("trains");
  const std::string line = get("line");
  const bool all = get("all") == "1" || get("all") == "true";
  *none = false;
  if (trains.empty() && line.empty() && !all) return *none = true, true;
  if ((!trains.empty()) + (!line.empty()) + all > 1) return *err = {400, "bad_selection", "choose one of train, line, all"}, false;
  int next = 0;
  if (!parse_next(get("next"), &next, err)) return false;
  return resolve(store, all, split_commas(trains), line, next, out, err);
}

bool selection_from_message(Store& store, const json& m, Selection* out, SelectionError* err) {
  const bool all = m.contains("all") && m["all"] == true;
  const bool has_trains = m.contains("trains"), has_line = m.contains("line");
  if (all + has_trains + has_line != 1) return *err = {400, "bad_selection", "a subscribe message needs one of trains, line, all"}, false;
  std::vector<std::string> trains;
  if (has_trains) {
    if (!m["trains"].is_array()) return *err = {400, "bad_selection", "'trains' must be an array of train ids"}, false;
    for (const auto& t : m["trains"]) {
      if (!t.is_string()) return *err = {400, "bad_selection", "'trains' must be an array of train ids"}, false;
      trains.push_back(t.get<std::string>());
    }
  }
  std::string line;
  if (has_line) {
    if (!m["line"].is_string()) return *err = {400, "bad_selection", "'line' must be a line id"}, false;
    line = m["line"].get<std::string>();
  }
  int next = 0;
  if (m.contains("next")) {
    if (!m["next"].is_number_integer() || m["next"].get<long long>() < 1 || m["next"].get<long long>() > 999)
      return *err = {400, "bad_selection", "'next' must be a number 1-999"}, false;
    next = m["next"].get<int>();
  }
  return resolve(store, all, trains, line, next, out, err);
}

}  // namespace paxsense::server
