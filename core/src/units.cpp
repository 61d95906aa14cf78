#include <mtk/error.hpp>
#include <mtk/units.hpp>

#include <charconv>
#include <cmath>
#include <cstdio>

namespace mtk {

namespace {
const LengthUnit known_units[] = {
    {1.0, "m"}, {0.01, "cm"}, {0.001, "mm"}, {0.0254, "in"}, {0.3048, "ft"}, {cmu_unit_metres, "cmu"},
};
}

std::optional<LengthUnit> parse_length_unit(const std::string& text) {
  for (const auto& u : known_units)
    if (u.name == text) return u;
  double metres = 0;
  auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), metres);
  if (ec == std::errc() && p == text.data() + text.size() && std::isfinite(metres) && metres > 0) return LengthUnit{metres, text + " m"};
  return std::nullopt;
}

double output_length_scale(double metres_per_unit, const std::string& unit) {
  if (unit == "source") return 1.0;
  const auto u = parse_length_unit(unit);
  if (!u) throw Error(ErrorCode::usage, "unknown unit '" + unit + "' (source, m, cm, mm, in, or metres per unit)");
  return metres_per_unit / u->metres;
}

std::string length_unit_name(double metres_per_unit) {
  for (const auto& u : known_units)
    if (std::abs(metres_per_unit - u.metres) <= 1e-6 * u.metres) return u.name;
  char text[64];
  std::snprintf(text, sizeof text, "%.9g m", metres_per_unit);
  return text;
}

LengthUnit guess_length_unit(double rest_height) {
  LengthUnit best = known_units[0];
  if (!(rest_height > 0) || !std::isfinite(rest_height)) return best;
  double best_distance = INFINITY;
  for (const auto& u : known_units) {
    if (u.name == "ft") continue;  // nobody records mocap in feet; it would shadow cmu/in
    double d = std::abs(std::log(rest_height * u.metres / 1.7));
    if (d < best_distance) {
      best_distance = d;
      best = u;
    }
  }
  return best;
}

}  // namespace mtk
