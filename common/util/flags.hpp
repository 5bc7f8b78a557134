#pragma once
// Minimal command-line flag parser shared by the executables.
//
// Flags are "--name VALUE", "--name=VALUE" or a bare "--name" for switches; everything else is
// a positional argument ("-" included). Unknown flags, a missing value or a repeated flag throw
// FlagError with a one-line message; help_text() lists every flag with its description.

#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace paxsense {

class FlagError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Flags {
 public:
  Flags(std::string usage, std::string description) : usage_(std::move(usage)), description_(std::move(description)) {}
  // A flag with a value; `def` is shown in help (empty: none).
  Flags& value(const std::string& name, const std::string& meta, const std::string& help, const std::string& def = "");
  Flags& toggle(const std::string& name, const std::string& help);

  // Parses argv[first..argc). Throws FlagError.
  void parse(int argc, char** argv, int first = 1);

  bool has(const std::string& name) const { return values_.count(name) > 0; }
  std::string get(const std::string& name, const std::string& fallback = "") const;
  double number(const std::string& name, double fallback) const;  // throws FlagError if not a number
  long integer(const std::string& name, long fallback) const;
  const std::vector<std::string>& positional() const { return positional_; }
  std::string help_text() const;

 private:
  struct Spec {
    std::string meta, help, def;
    bool takes_value;
  };
  std::string usage_, description_;
  std::vector<std::string> order_;
  std::map<std::string, Spec> specs_;
  std::map<std::string, std::string> values_;
  std::vector<std::string> positional_;
};

}  // namespace paxsense
