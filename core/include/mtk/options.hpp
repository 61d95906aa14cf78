#pragma once
// Plugin options: each plugin declares what it accepts (name, type, default, help), and
// user-given KEY=VALUE pairs are checked against that before the plugin runs.

#include <limits>
#include <map>
#include <string>
#include <vector>

namespace mtk {

// Options as given, by name: what --opt KEY=VALUE, a filter spec or Python keywords give,
// before Options::resolve checks them against a plugin's specs.
using OptionValues = std::map<std::string, std::string>;

enum class OptionType { boolean, integer, number, string, choice, path };
const char* to_string(OptionType type);

struct OptionSpec {
  std::string name;
  OptionType type = OptionType::string;
  std::string default_value;  // empty: no default (the option is optional and absent)
  std::string help;
  std::vector<std::string> choices;  // for OptionType::choice
  // Allowed range of an integer or number, both ends included.
  double minimum = -std::numeric_limits<double>::infinity();
  double maximum = std::numeric_limits<double>::infinity();
};

// Option keys are spelled with '_' (kl_weight, max_memory, rotation_order), as Python
// keywords are. The '-' spellings of mtk 0.1 (max_memory, rotation-order, start-time,
// end-time) are accepted, with a warning, until mtk 0.2: this maps a key to its spelling.
std::string canonical_option_key(std::string key);

// The "max_memory" option of importers and filters whose output can outgrow their input
// (frames resampled from sparse keys, rows that become many joints): megabytes the motion
// may take, 0 for motion_budget_bytes' default.
OptionSpec max_memory_option();

// Resolved options: every declared option with a default is present, values are checked.
class Options {
 public:
  Options() = default;

  // Checks `given` against `specs` and fills in defaults. Throws Error(usage) naming the
  // plugin and the key for an unknown key or a value of the wrong type.
  // A key in an old spelling is taken as canonical_option_key(key) and, with
  // `old_spellings`, listed there so the caller can warn.
  static Options resolve(const std::vector<OptionSpec>& specs, const std::map<std::string, std::string>& given, const std::string& plugin,
                         std::vector<std::string>* old_spellings = nullptr);

  bool has(const std::string& key) const { return values_.count(key) != 0; }
  const std::string& get(const std::string& key) const;  // throws Error(internal) if absent
  bool get_bool(const std::string& key) const;
  long long get_int(const std::string& key) const;
  double get_number(const std::string& key) const;

  const std::map<std::string, std::string>& values() const { return values_; }
  void set(const std::string& key, std::string value) { values_[key] = std::move(value); }

 private:
  std::map<std::string, std::string> values_;
};

// The "fps" option of importers that can override the file's rate: 0 for "auto", else a
// frame rate in (0, 10000]. Throws Error(usage) for anything else.
double frame_rate_option(const Options& options);

// A number as messages and option values show it: %g ("30", "0.0083", "1e+300").
std::string number_text(double value);

// Parses "KEY=VALUE" into the map; throws Error(usage) without '='.
void parse_option_assignment(const std::string& text, std::map<std::string, std::string>& into);

}  // namespace mtk
