#include "fbx_curve.hpp"

#include <mtk/error.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>

namespace mtk::fbx {

// The keys' Bezier handles from FBX 7's key attributes: flags, four floats (slopes, packed
// weights as float bits) and run lengths; key times in ticks.
void build_keys(const Document& document, const Node& node, const std::vector<std::int64_t>& times, const std::vector<double>& values,
                const std::vector<std::int64_t>& flags, const std::vector<double>& data, const std::vector<std::int64_t>& counts,
                Curve& curve);

namespace {

// KeyAttrFlags bits (the FBX SDK's FbxAnimCurveDef).
constexpr std::uint32_t interpolation_constant = 0x2, interpolation_linear = 0x4, interpolation_cubic = 0x8;
constexpr std::uint32_t tangent_tcb = 0x200, tangent_user = 0x400, tangent_break = 0x800;
constexpr std::uint32_t constant_next = 0x100;
constexpr std::uint32_t tangent_clamp = 0x1000, tangent_time_independent = 0x2000, tangent_clamp_progressive = 0x4000;
constexpr std::uint32_t weighted_right = 0x1000000, weighted_next_left = 0x2000000;
constexpr double default_weight = 1.0 / 3.0;
// Maya's threshold for "clamped" tangents: a neighbour this close in value flattens the key.
constexpr double clamp_threshold = 1e-8;

// The slope an auto tangent gets at a key between two others (value per second; times in
// seconds). Maya and MotionBuilder blend the chord with the two one-sided slopes, lean it
// toward one side by the bias (percent; past 500 an absolute term), then clamp it so the
// curve does not overshoot either neighbour.
double auto_slope(double t0, double t1, double t2, double v0, double v1, double v2, double w_left, double w_right, double bias,
                  std::uint32_t flags) {
  if ((flags & tangent_clamp) && std::min(std::abs(v0 - v1), std::abs(v2 - v1)) <= clamp_threshold) return 0;
  double slope = (v2 - v0) / (t2 - t0);
  if (!(flags & tangent_time_independent)) {
    const double left = (v1 - v0) / (t1 - t0), right = (v2 - v1) / (t2 - t1);
    const double along = (t1 - t0) / (t2 - t0);
    slope = 0.5 * slope + 0.5 * (left * (1 - along) + right * along);
    const double lean = std::abs(bias) / 100;
    if (lean > 1e-4) {
      const double toward = bias > 0 ? right : left;
      const double delta = toward - slope;
      slope = slope * (1 - lean) + toward * lean;
      if (const double extra = lean - 5; extra > 0) slope += extra * extra * ((std::abs(delta) > 1e-5 ? delta : bias) > 0 ? 1 : -1) * 40;
    }
  }
  if (flags & tangent_clamp_progressive) {
    const double sign = slope >= 0 ? 1 : -1;
    double magnitude = sign * slope;
    const double reach_left = w_left * (t1 - t0), reach_right = w_right * (t2 - t1);
    double max_left = reach_left > 0 ? sign * (v1 - v0) / reach_left : 0, max_right = reach_right > 0 ? sign * (v2 - v1) / reach_right : 0;
    if (!(max_left > 0)) max_left = 0;
    if (!(max_right > 0)) max_right = 0;
    magnitude = std::min({magnitude, max_left, max_right});
    slope = sign * magnitude;
  }
  return slope;
}

// At a curve's first or last key an auto tangent follows its one segment.
double auto_slope_one_side(double ta, double tb, double va, double vb, double bias, std::uint32_t flags) {
  if (flags & tangent_clamp_progressive) return 0;
  if ((flags & tangent_clamp) && std::abs(vb - va) <= clamp_threshold) return 0;
  double slope = (vb - va) / (tb - ta);
  if (!(flags & tangent_time_independent))
    if (const double extra = std::abs(bias) / 100 - 5; extra > 0) slope += extra * extra * (bias > 0 ? 1 : -1) * 40;
  return slope;
}

// The Bezier parameter at which a segment's time reaches `x` (0..1 of the segment), for
// handles at x1 and x2 (0..1): Newton's method, kept inside a shrinking bracket.
double bezier_parameter(double x1, double x2, double x) {
  const double a = 3 * x1 - 3 * x2 + 1, b = 3 * x2 - 6 * x1, c = 3 * x1;
  double lo = 0, hi = 1, s = x;
  for (int k = 0; k < 64; ++k) {
    const double f = ((a * s + b) * s + c) * s - x;
    if (std::abs(f) <= 1e-15) break;
    if (f > 0)
      hi = s;
    else
      lo = s;
    const double d = (3 * a * s + 2 * b) * s + c;
    double next = d != 0 ? s - f / d : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    s = next;
  }
  return s;
}

// Keys at a frame are matched despite the rounding of their ticks through floats
// (Blender's run 1e-6 s early by the end of a clip); 10 microseconds is far below a frame.
constexpr double snap = ticks_per_second * 1e-5;

// The value between keys a and b (a.time < time < b.time).
double between(const CurveKey& a, const CurveKey& b, double time) {
  if (time - a.time <= snap) return a.value;
  if (b.time - time <= snap) return b.value;
  const double span = b.time - a.time, u = (time - a.time) / span;
  switch (a.interpolation) {
    case Interpolation::constant_previous:
      return a.value;
    case Interpolation::constant_next:
      return b.value;
    case Interpolation::linear:
      return a.value * (1 - u) + b.value * u;
    case Interpolation::cubic:
      break;
  }
  const double s = bezier_parameter(a.right_dt / span, 1 - b.left_dt / span, u);
  const double r = 1 - s;
  const double y0 = a.value, y1 = a.value + a.right_dv, y2 = b.value - b.left_dv, y3 = b.value;
  return r * r * r * y0 + 3 * s * r * (r * y1 + s * y2) + s * s * s * y3;
}

}  // namespace

void Curve::sample(double start, double step, int count, double* out) const {
  if (keys.empty()) {
    std::fill(out, out + count, default_value);
    return;
  }
  std::size_t next = 0;  // the first key after the time
  for (int f = 0; f < count; ++f) {
    const double time = start + f * step;
    if (time <= keys.front().time + snap) {
      out[f] = keys.front().value;
      continue;
    }
    if (time >= keys.back().time - snap) {
      out[f] = keys.back().value;
      continue;
    }
    while (next < keys.size() && keys[next].time <= time) ++next;
    out[f] = between(keys[next - 1], keys[next], time);
  }
}

Curve read_curve(const Document& document, const Node& node, std::uint64_t max_keys) {
  Curve curve;
  const auto array = [&](std::string_view name) -> const Property* {
    const Node* n = document.child(&node, name);
    if (!n) return nullptr;
    const std::span<const Property> p = document.properties(*n);
    return p.empty() ? nullptr : &p[0];
  };
  if (const Node* d = document.child(&node, "Default"); d && d->property_count > 0) curve.default_value = document.properties(*d)[0].number;
  const Property* times_property = array("KeyTime");
  const Property* values_property = array("KeyValueFloat");
  if (!values_property) values_property = array("KeyValueDouble");
  if (!times_property && !values_property) return curve;
  if (!times_property || !values_property) document.fail(node, "an AnimationCurve has KeyTime or KeyValueFloat but not both");
  const std::vector<std::int64_t> times = document.integers(*times_property, max_keys);
  const std::vector<double> values = document.numbers(*values_property, max_keys);
  curve.single_precision = values_property->type == 'f';
  if (times.size() != values.size())
    document.fail(node,
                  "an AnimationCurve has " + std::to_string(times.size()) + " key times but " + std::to_string(values.size()) + " values");
  std::vector<std::int64_t> flags{interpolation_linear}, counts{static_cast<std::int64_t>(times.size())};
  std::vector<double> data{0, 0, 0, 0};
  if (const Property* f = array("KeyAttrFlags")) flags = document.integers(*f, max_keys);
  if (const Property* d = array("KeyAttrDataFloat")) data = document.numbers(*d, 4 * max_keys);
  if (const Property* c = array("KeyAttrRefCount")) counts = document.integers(*c, max_keys);
  if (flags.size() != counts.size() || data.size() != 4 * counts.size())
    document.fail(node, "an AnimationCurve's KeyAttrFlags, KeyAttrDataFloat and KeyAttrRefCount disagree in length");
  // The packed weights are an integer's bits stored as a float. ASCII files (the FBX SDK's)
  // write every one of these floats as its bits, an integer; a writer that wrote decimals
  // instead is read as it wrote.
  if (!document.binary()) {
    const bool bits =
        std::all_of(data.begin(), data.end(), [](double v) { return v == std::floor(v) && v >= -2147483648.0 && v <= 2147483647.0; });
    if (bits)
      for (double& v : data) v = std::bit_cast<float>(static_cast<std::int32_t>(v));
  }

  build_keys(document, node, times, values, flags, data, counts, curve);
  return curve;
}

void build_keys(const Document& document, const Node& node, const std::vector<std::int64_t>& times, const std::vector<double>& values,
                const std::vector<std::int64_t>& flags, const std::vector<double>& data, const std::vector<std::int64_t>& counts,
                Curve& curve) {
  const std::size_t n = times.size();
  curve.keys.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    curve.keys[k].time = static_cast<double>(times[k]);
    curve.keys[k].value = values[k];
    if (k > 0 && times[k] <= times[k - 1])
      document.fail(node, "an AnimationCurve's key times do not increase (key " + std::to_string(k + 1) + ")");
    if (!std::isfinite(values[k]))
      document.fail(node, "an AnimationCurve has a value that is not a number (key " + std::to_string(k + 1) + ")");
  }
  std::size_t attribute = 0;
  std::int64_t left_in_run = counts.empty() ? 0 : counts[0];
  double slope_left = 0, weight_left = default_weight;
  const double to_seconds = 1 / ticks_per_second;
  for (std::size_t k = 0; k < n; ++k) {
    while (left_in_run <= 0) {
      if (++attribute >= counts.size()) document.fail(node, "an AnimationCurve's KeyAttrRefCount covers fewer keys than it has");
      left_in_run = counts[attribute];
    }
    --left_in_run;
    CurveKey& key = curve.keys[k];
    const auto f = static_cast<std::uint32_t>(flags[attribute]);
    const double* attr = &data[4 * attribute];
    const double t = key.time * to_seconds;
    const bool has_prev = k > 0, has_next = k + 1 < n;
    const double t_prev = has_prev ? curve.keys[k - 1].time * to_seconds : t, t_next = has_next ? curve.keys[k + 1].time * to_seconds : t;
    const double v_prev = has_prev ? curve.keys[k - 1].value : key.value, v_next = has_next ? curve.keys[k + 1].value : key.value;

    double slope_right = attr[0], next_slope_left = attr[1];
    double weight_right = default_weight, next_weight_left = default_weight;
    if (f & (weighted_right | weighted_next_left)) {
      const std::uint32_t packed = std::bit_cast<std::uint32_t>(static_cast<float>(attr[2]));
      if (f & weighted_right) weight_right = static_cast<double>(packed & 0xffff) * 1e-4;
      if (f & weighted_next_left) next_weight_left = static_cast<double>(packed >> 16) * 1e-4;
    }
    if (f & interpolation_constant) {
      key.interpolation = (f & constant_next) ? Interpolation::constant_next : Interpolation::constant_previous;
      slope_right = next_slope_left = 0;
      weight_right = next_weight_left = default_weight;
    } else if (f & interpolation_cubic) {
      key.interpolation = Interpolation::cubic;
      if (f & tangent_tcb) {
        const bool edge = !has_prev || !has_next;
        const double in = has_prev ? (key.value - v_prev) / (t - t_prev) : 0, out = has_next ? (v_next - key.value) / (t_next - t) : 0;
        const double tension = attr[0], continuity = attr[1], bias = attr[2], factor = edge ? 1.0 : 0.5;
        const double g = factor * (1 - tension);
        slope_left = g * ((1 + bias) * (1 - continuity) * in + (1 - bias) * (1 + continuity) * out);
        slope_right = g * ((1 + bias) * (1 + continuity) * in + (1 - bias) * (1 - continuity) * out);
        next_slope_left = 0;
        next_weight_left = default_weight;
      } else if (f & tangent_user) {
        // User tangents keep the slopes written (broken or not).
      } else if (has_prev && has_next) {  // auto
        if (std::abs(slope_left + slope_right) <= 1e-4) {
          slope_left = slope_right = auto_slope(t_prev, t, t_next, v_prev, key.value, v_next, weight_left, weight_right, slope_right, f);
        } else {
          const double left = auto_slope(t_prev, t, t_next, v_prev, key.value, v_next, weight_left, weight_right, -slope_left, f);
          slope_right = auto_slope(t_prev, t, t_next, v_prev, key.value, v_next, weight_left, weight_right, slope_right, f);
          slope_left = left;
        }
      } else if (has_prev) {
        slope_left = slope_right = auto_slope_one_side(t_prev, t, v_prev, key.value, -slope_left, f);
      } else if (has_next) {
        slope_left = slope_right = auto_slope_one_side(t, t_next, key.value, v_next, slope_right, f);
      } else {
        slope_left = slope_right = 0;
      }
      (void)tangent_break;
    } else {  // linear, and anything unknown
      key.interpolation = Interpolation::linear;
      weight_right = next_weight_left = default_weight;
      slope_right = next_slope_left = has_next ? (v_next - key.value) / (t_next - t) : 0;
    }
    if (has_prev) {
      key.left_dt = weight_left * (key.time - curve.keys[k - 1].time);
      key.left_dv = slope_left * key.left_dt * to_seconds;
    }
    if (has_next) {
      key.right_dt = weight_right * (curve.keys[k + 1].time - key.time);
      key.right_dv = slope_right * key.right_dt * to_seconds;
    }
    slope_left = next_slope_left;
    weight_left = next_weight_left;
  }
}

Curve read_legacy_curve(const Document& document, const Node& channel, std::uint64_t max_keys) {
  Curve curve;
  if (const Node* d = document.child(&channel, "Default"); d && d->property_count > 0)
    curve.default_value = document.properties(*d)[0].number;
  const Node* key_node = document.child(&channel, "Key");
  if (!key_node) return curve;
  int version = 4005;
  if (const Node* v = document.child(&channel, "KeyVer"); v && v->property_count > 0)
    version = static_cast<int>(document.properties(*v)[0].integer);
  // "Key: time, value, mode[, parameters], time, value, ...": numbers and one-letter words
  // (binary files store the letters as numbers).
  std::vector<const Property*> tokens;
  for (const Property& p : document.properties(*key_node)) {
    if (p.is_array()) {
      document.fail(*key_node, "a 6.x Key list holds an array");
    }
    tokens.push_back(&p);
  }
  std::size_t at = 0;
  const auto fail = [&](const std::string& message) -> void { document.fail(*key_node, "a 6.x Key list " + message); };
  const auto number = [&]() -> double {
    if (at >= tokens.size()) fail("ends inside a key");
    const Property* p = tokens[at++];
    if (!p->is_number()) fail("has '" + printable(p->text) + "' where a number belongs");
    return p->number;
  };
  const auto letter = [&]() -> char {
    if (at >= tokens.size()) fail("ends inside a key");
    const Property* p = tokens[at++];
    if (p->type == 'S' && p->text.size() == 1) return p->text[0];
    if (p->is_number() && p->number >= 32 && p->number < 127) return static_cast<char>(p->number);
    fail("has a key mode that is not a letter");
    return 0;
  };
  std::vector<std::int64_t> times, flags, counts;
  std::vector<double> values, data;
  const auto packed = [](double right, double next_left) {
    const auto r = static_cast<std::uint32_t>(std::clamp(right, 0.0, 6.5535) * 10000 + 0.5),
               l = static_cast<std::uint32_t>(std::clamp(next_left, 0.0, 6.5535) * 10000 + 0.5);
    return static_cast<double>(std::bit_cast<float>((r & 0xffff) | ((l & 0xffff) << 16)));
  };
  while (at < tokens.size()) {
    if (times.size() >= max_keys) fail("holds more keys than the memory budget allows");
    const double time = number(), value = number();
    if (!(std::abs(time) < 9.2e18)) fail("has a key time out of range");
    times.push_back(static_cast<std::int64_t>(time));
    values.push_back(value);
    std::int64_t f = interpolation_linear;
    std::array<double, 4> attr{0, 0, 0, 0};
    const char mode = letter();
    if (mode == 'C') {
      f = interpolation_constant;
      if (version >= 4004 && letter() == 'n') f |= constant_next;
    } else if (mode == 'U') {
      f = interpolation_cubic;
      const char slopes = letter();
      int weight_groups = 1;
      if (slopes == 's' || slopes == 'b') {  // two explicit slopes: right, next left
        f |= tangent_user | (slopes == 'b' ? tangent_break : 0);
        attr[0] = number();
        attr[1] = number();
        if (version == 4003) weight_groups = 0;
      } else {
        // Auto-like modes ('a' in baked files; 'p', 'q', 't', 'd' whose parameters no
        // documentation explains): auto tangents, clamped so nothing overshoots.
        f |= tangent_clamp_progressive | tangent_time_independent;
        int skip = 0;
        if (slopes == 'a')
          weight_groups = version <= 4004 ? 0 : 1;
        else if (slopes == 'p' || slopes == 'q')
          skip = 2, weight_groups = version <= 4004 ? 1 : 2;
        else if (slopes == 't')
          skip = 3, weight_groups = 0;
        else if (slopes == 'd')
          skip = 1;
        else
          fail(std::string("has an unknown slope mode '") + printable(std::string_view(&slopes, 1)) + "'");
        for (int k = 0; k < skip; ++k) number();
      }
      double right = default_weight, next_left = default_weight;
      bool weighted = false;
      for (int g = 0; g < weight_groups; ++g) {
        const char w = letter();
        if (w == 'a')
          right = number(), next_left = number(), weighted = true;
        else if (w == 'l')
          next_left = number(), weighted = true;
        else if (w == 'r')
          right = number(), weighted = true;
        else if (w != 'n' && w != 'c')
          fail(std::string("has an unknown weight mode '") + printable(std::string_view(&w, 1)) + "'");
      }
      if (weighted) {
        f |= weighted_right | weighted_next_left;
        attr[2] = packed(right, next_left);
      }
    } else if (mode != 'L') {
      fail(std::string("has an unknown key mode '") + printable(std::string_view(&mode, 1)) + "'");
    }
    flags.push_back(f);
    data.insert(data.end(), attr.begin(), attr.end());
    counts.push_back(1);
  }
  if (const Node* count = document.child(&channel, "KeyCount");
      count && count->property_count > 0 && document.properties(*count)[0].integer != static_cast<std::int64_t>(times.size()))
    document.fail(*key_node, "a 6.x Key list holds " + std::to_string(times.size()) + " keys, not the " +
                                 std::to_string(document.properties(*count)[0].integer) + " KeyCount states");
  curve.single_precision = false;
  if (!times.empty()) build_keys(document, *key_node, times, values, flags, data, counts, curve);
  return curve;
}

}  // namespace mtk::fbx
