#pragma once
// Length units by name, and a guess for files that do not say (BVH).

#include <optional>
#include <string>

namespace mtk {

struct LengthUnit {
  double metres = 1.0;  // metres per unit
  std::string name;     // "m", "cm", "mm", "in", "ft", "cmu"
};

// CMU ASF/AMC and its BVH conversions: (1/0.45) inch, per the CMU FAQ.
inline constexpr double cmu_unit_metres = 0.0254 / 0.45;

// "m", "cm", "mm", "in", "ft", "cmu", or a positive number of metres per unit.
std::optional<LengthUnit> parse_length_unit(const std::string& text);

// The factor from a clip's unit to an exporter's `unit` option: 1 for "source", else
// metres_per_unit over the named unit's metres. Throws Error(usage) for an unknown unit.
double output_length_scale(double metres_per_unit, const std::string& unit);

// How messages and `mtk info` name a unit of this many metres: "m", "cm", "mm", "in", "ft"
// or "cmu" when it is one of them (within a millionth), else "0.0123 m".
std::string length_unit_name(double metres_per_unit);

// The unit among m, cm, mm, in and cmu that makes a skeleton of this rest height closest
// to a standing adult (1.7 m). A guess, meant for human skeletons.
LengthUnit guess_length_unit(double rest_height);

}  // namespace mtk
