#pragma once
// An FBX AnimationCurve: keys at FBX times (ticks of 1/46186158000 s) with constant,
// linear or cubic interpolation, cubic tangents given (user, broken), solved (auto, with
// clamping and bias as Maya and MotionBuilder write it) or from tension, continuity and
// bias (TCB); weighted tangents included. Evaluated as the FBX SDK does: each cubic segment
// is a Bezier in (time, value) whose time is solved for the asked time.

#include "fbx_document.hpp"

#include <cstdint>
#include <vector>

namespace mtk::fbx {

inline constexpr double ticks_per_second = 46186158000.0;

enum class Interpolation : unsigned char { constant_previous, constant_next, linear, cubic };

struct CurveKey {
  double time = 0;  // ticks
  double value = 0;
  Interpolation interpolation = Interpolation::linear;  // of the segment that starts here
  // Bezier handles in (ticks, value) relative to the key: left reaches back, right forward.
  double left_dt = 0, left_dv = 0, right_dt = 0, right_dv = 0;
};

struct Curve {
  std::vector<CurveKey> keys;    // by time
  double default_value = 0;      // when there are no keys
  bool single_precision = true;  // values stored as floats (KeyValueFloat in a binary file)

  // The values at start, start + step, ... (`count` times, ticks, increasing), in one pass:
  // the first key's before the keys, the last key's after them.
  void sample(double start, double step, int count, double* out) const;
};

// Reads the KeyTime, KeyValueFloat, KeyAttrFlags, KeyAttrDataFloat and KeyAttrRefCount of an
// AnimationCurve node; at most `max_keys` keys. Throws Error(bad_input) naming the node.
Curve read_curve(const Document& document, const Node& node, std::uint64_t max_keys);

// The same from an FBX 6.x take's channel ("Channel: "X" { Default, KeyVer, KeyCount, Key }):
// keys listed as time, value, mode (L linear, C constant, U cubic with its slope and
// weight modes).
Curve read_legacy_curve(const Document& document, const Node& channel, std::uint64_t max_keys);

}  // namespace mtk::fbx
