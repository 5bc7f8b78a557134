#include "common/util/flags.hpp"

#include <cmath>
#include <cstdlib>
#include <sstream>

namespace paxsense {

Flags& Flags::value(const std::string& name, const std::string& meta, const std::string& help, const std::string& def) {
  order_.push_back(name);
  specs_[name] = {meta, help, def, true};
  return *this;
}

Flags& Flags::toggle(const std::string& name, const std::string& help) {
  order_.push_back(name);
  specs_[name] = {"", help, "", false};
  return *this;
}

void Flags::parse(int argc, char** argv, int first) {
  for (int i = first; i < argc; ++i) {
    std::string a = argv[i];
    if (a.size() < 3 || a.compare(0, 2, "--") != 0) {
      if (a.size() > 1 && a[0] == '-' && a != "-" && a != "-h") throw FlagError("unknown option '" + a + "' (see --help)");
      if (a == "-h") a = "--help";
      else {
        positional_.push_back(a);
        continue;
      }
    }
    std::string name = a.substr(2), val;
    bool inline_val = false;
    if (auto eq = name.find('='); eq != std::string::npos) {
      val = name.substr(eq + 1);
      name = name.substr(0, eq);
      inline_val = true;
    }
    auto it = specs_.find(name);
    if (it == specs_.end()) throw FlagError("unknown option '--" + name + "' (see --help)");
    if (values_.count(name)) throw FlagError("option '--" + name + "' given twice");
    if (it->second.takes_value) {
      if (!inline_val) {
        if (i + 1 >= argc) throw FlagError("option '--" + name + "' needs a value (" + it->second.meta + ")");
        val = argv[++i];
      }
    } else if (inline_val) {
      throw FlagError("option '--" + name + "' takes no value");
    }
    values_[name] = val;
  }
}

std::string Flags::get(const std::string& name, const std::string& fallback) const {
  auto it = values_.find(name);
  if (it != values_.end()) return it->second;
  auto s = specs_.find(name);
  if (s != specs_.end() && !s->second.def.empty()) return s->second.def;
  return fallback;
}

double Flags::number(const std::string& name, double fallback) const {
  const std::string v = get(name);
  if (v.empty()) return fallback;
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  if (end == v.c_str() || *end != '\0' || !std::isfinite(d)) throw FlagError("option '--" + name + "' must be a number, got '" + v + "'");
  return d;
}

long Flags::integer(const std::string& name, long fallback) const {
  const std::string v = get(name);
  if (v.empty()) return fallback;
  char* end = nullptr;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (end == v.c_str() || *end != '\0') throw FlagError("option '--" + name + "' must be an integer, got '" + v + "'");
  return n;
}

std::string Flags::help_text() const {
  std::ostringstream o;
  o << "usage: " << usage_ << "\n\n" << description_ << "\n\noptions:\n";
  for (const auto& n : order_) {
    const Spec& s = specs_.at(n);
    std::string left = "  --" + n + (s.takes_value ? " " + s.meta : "");
    o << left;
    if (left.size() < 30) o << std::string(30 - left.size(), ' ');
    else o << "\n" << std::string(30, ' ');
    o << s.help;
    if (!s.def.empty()) o << " (default: " << s.def << ")";
    o << "\n";
  }
  return o.str();
}

}  // namespace paxsense
