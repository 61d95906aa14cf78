#include <mtk/error.hpp>
#include <mtk/options.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace mtk {

const char* to_string(OptionType type) {
  switch (type) {
    case OptionType::boolean:
      return "bool";
    case OptionType::integer:
      return "int";
    case OptionType::number:
      return "number";
    case OptionType::string:
      return "string";
    case OptionType::choice:
      return "choice";
    case OptionType::path:
      return "path";
  }
  return "?";
}

namespace {

bool parse_bool(const std::string& v, bool& out) {
  if (v == "1" || v == "true" || v == "yes" || v == "on") {
    out = true;
    return true;
  }
  if (v == "0" || v == "false" || v == "no" || v == "off") {
    out = false;
    return true;
  }
  return false;
}

bool parse_int(const std::string& v, long long& out) {
  auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), out);
  return ec == std::errc() && p == v.data() + v.size() && !v.empty();
}

bool parse_number(const std::string& v, double& out) {
  auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), out);
  return ec == std::errc() && p == v.data() + v.size() && !v.empty() && std::isfinite(out);
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

std::string range_text(const OptionSpec& spec) {
  const bool low = std::isfinite(spec.minimum), high = std::isfinite(spec.maximum);
  if (low && high) return "from " + number_text(spec.minimum) + " to " + number_text(spec.maximum);
  if (low) return "at least " + number_text(spec.minimum);
  return "at most " + number_text(spec.maximum);
}

void check_value(const OptionSpec& spec, const std::string& value, const std::string& plugin) {
  bool ok = true;
  bool b;
  long long i = 0;
  double d = 0;
  switch (spec.type) {
    case OptionType::boolean:
      ok = parse_bool(value, b);
      break;
    case OptionType::integer:
      ok = parse_int(value, i);
      break;
    case OptionType::number:
      ok = parse_number(value, d);
      break;
    case OptionType::choice: {
      ok = false;
      for (const auto& c : spec.choices) ok = ok || c == value;
      if (!ok)
        throw Error(ErrorCode::usage,
                    "option '" + spec.name + "' of " + plugin + " must be one of: " + join(spec.choices) + " (got '" + value + "')");
      break;
    }
    case OptionType::string:
    case OptionType::path:
      break;
  }
  if (!ok)
    throw Error(ErrorCode::usage, "option '" + spec.name + "' of " + plugin + " expects " + to_string(spec.type) + ", got '" + value + "'");
  if (spec.type == OptionType::integer) d = static_cast<double>(i);
  if ((spec.type == OptionType::integer || spec.type == OptionType::number) && !(d >= spec.minimum && d <= spec.maximum))
    throw Error(ErrorCode::usage, "option '" + spec.name + "' of " + plugin + " must be " + range_text(spec) + ", got '" + value + "'");
}

}  // namespace

double frame_rate_option(const Options& options) {
  const std::string& fps = options.get("fps");
  if (fps == "auto") return 0;
  Options probe;
  probe.set("fps", fps);
  const double rate = probe.get_number("fps");
  if (!(rate > 0) || rate > 10000) throw Error(ErrorCode::usage, "fps must be auto or a rate in (0, 10000], got '" + fps + "'");
  return rate;
}

std::string number_text(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

std::string canonical_option_key(std::string key) {
  std::replace(key.begin(), key.end(), '-', '_');
  return key;
}

Options Options::resolve(const std::vector<OptionSpec>& specs, const std::map<std::string, std::string>& given, const std::string& plugin,
                         std::vector<std::string>* old_spellings) {
  Options out;
  for (const auto& [given_key, value] : given) {
    const std::string key = canonical_option_key(given_key);
    if (key != given_key && old_spellings) old_spellings->push_back(given_key);
    const OptionSpec* spec = nullptr;
    for (const auto& s : specs)
      if (s.name == key) spec = &s;
    if (!spec) {
      std::vector<std::string> names;
      for (const auto& s : specs) names.push_back(s.name);
      throw Error(ErrorCode::usage, "unknown option '" + given_key + "' for " + plugin +
                                        (names.empty() ? " (it takes no options)" : " (known: " + join(names) + ")"));
    }
    check_value(*spec, value, plugin);
    out.values_[key] = value;
  }
  for (const auto& s : specs)
    if (!out.has(s.name) && !s.default_value.empty()) out.values_[s.name] = s.default_value;
  return out;
}

const std::string& Options::get(const std::string& key) const {
  auto it = values_.find(key);
  if (it == values_.end()) throw Error(ErrorCode::internal, "option '" + key + "' was not declared or has no default");
  return it->second;
}

bool Options::get_bool(const std::string& key) const {
  bool b = false;
  if (!parse_bool(get(key), b)) throw Error(ErrorCode::usage, "option '" + key + "' is not a boolean: " + get(key));
  return b;
}

long long Options::get_int(const std::string& key) const {
  long long i = 0;
  if (!parse_int(get(key), i)) throw Error(ErrorCode::usage, "option '" + key + "' is not an integer: " + get(key));
  return i;
}

double Options::get_number(const std::string& key) const {
  double d = 0;
  if (!parse_number(get(key), d)) throw Error(ErrorCode::usage, "option '" + key + "' is not a number: " + get(key));
  return d;
}

OptionSpec max_memory_option() {
  OptionSpec spec{"max_memory", OptionType::number, "0", "megabytes the motion may take (0: 32 MB plus 16 times the input's size)"};
  spec.minimum = 0;
  return spec;
}

void parse_option_assignment(const std::string& text, std::map<std::string, std::string>& into) {
  auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) throw Error(ErrorCode::usage, "expected KEY=VALUE, got '" + text + "'");
  into[text.substr(0, eq)] = text.substr(eq + 1);
}

}  // namespace mtk
