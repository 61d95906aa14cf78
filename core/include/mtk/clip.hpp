#pragma once
// A clip is what every importer produces and every exporter consumes: a skeleton, its
// motion, and the facts needed to interpret them (units, up axis, where it came from).

#include <mtk/motion.hpp>
#include <mtk/skeleton.hpp>

#include <cmath>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace mtk {

enum class UpAxis : unsigned char { y, z };
const char* to_string(UpAxis up);

struct Metadata {
  std::string source_path;       // file the clip was read from, empty if synthesized
  std::string source_format;     // importer name
  std::string name;              // e.g. the ASF :name or the file stem
  double metres_per_unit = 1.0;  // length unit of offsets and translations
  std::string unit_name = "m";   // how that unit was described ("m", "cm", "CMU (in/0.45)", ...)
  bool unit_guessed = false;     // true when the file did not say and the importer guessed
  UpAxis up = UpAxis::y;
  std::vector<std::pair<std::string, std::string>> properties;  // free-form, e.g. ASF :documentation
};

// Which joints touch the ground at each frame (foot contacts, as the contacts filter finds
// them): a flag per frame per named joint. Empty unless something filled it; filters that
// change the frames keep it in step (trim slices it, resample takes the nearest frame).
struct Contacts {
  std::vector<std::string> joints;   // joint names, or "joint@end" for a joint's End Site
  std::vector<unsigned char> flags;  // frame-major: flags[frame * joints.size() + k], 1 in contact

  bool empty() const { return joints.empty(); }
  bool at(int frame, std::size_t k) const { return flags[static_cast<std::size_t>(frame) * joints.size() + k] != 0; }
  // Frames [begin, end) of them.
  Contacts slice(int begin, int end) const;
};

// Named points tracked over the frames, beside the joints: optical markers as a C3D file
// holds them. A position per frame per marker, in the clip's unit and axes; NaN where the
// marker was not seen (a gap). Filters that change the frames or the space keep them in
// step; the others drop them (Plugin::supports("markers")).
struct Markers {
  std::vector<std::string> names;
  std::vector<std::string> descriptions;  // empty, or one per name
  std::vector<Vec3> positions;            // frame-major: positions[frame * names.size() + k]

  bool empty() const { return names.empty(); }
  std::size_t count() const { return names.size(); }
  Vec3& at(int frame, std::size_t k) { return positions[static_cast<std::size_t>(frame) * names.size() + k]; }
  const Vec3& at(int frame, std::size_t k) const { return positions[static_cast<std::size_t>(frame) * names.size() + k]; }
  bool seen(int frame, std::size_t k) const { return !std::isnan(at(frame, k).x()); }
  // Frames [begin, end) of them.
  Markers slice(int begin, int end) const;
};

struct Clip {
  Skeleton skeleton;  // may be empty when the clip holds markers
  Motion motion;
  Metadata metadata;
  Contacts contacts;
  Markers markers;

  bool has_skeleton() const { return !skeleton.joints.empty(); }
};

// The frame rates a clip may have: beyond them no capture is sampled, and frame times or
// frame counts derived from the rate stop being numbers a file can hold.
inline constexpr double min_frame_rate = 0.001, max_frame_rate = 100000;

// Everything wrong with a clip: hierarchy problems, sizes that disagree, non-finite
// values, non-unit quaternions, a frame rate that is not positive, no joints and no
// markers. Empty if none.
std::vector<std::string> problems(const Clip& clip);

// Throws Error(bad_input) listing the first problems, if any. `what` names the clip
// (its file) in the message.
void validate(const Clip& clip, const std::string& what);

}  // namespace mtk
