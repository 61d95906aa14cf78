#pragma once
// A clip is what every importer produces and every exporter consumes: a skeleton, its
// motion, and the facts needed to interpret them (units, up axis, where it came from).

#include <mtk/motion.hpp>
#include <mtk/skeleton.hpp>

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

struct Clip {
  Skeleton skeleton;
  Motion motion;
  Metadata metadata;
  Contacts contacts;
};

// The frame rates a clip may have: beyond them no capture is sampled, and frame times or
// frame counts derived from the rate stop being numbers a file can hold.
inline constexpr double min_frame_rate = 0.001, max_frame_rate = 100000;

// Everything wrong with a clip: hierarchy problems, sizes that disagree, non-finite
// values, non-unit quaternions, a frame rate that is not positive. Empty if none.
std::vector<std::string> problems(const Clip& clip);

// Throws Error(bad_input) listing the first problems, if any. `what` names the clip
// (its file) in the message.
void validate(const Clip& clip, const std::string& what);

}  // namespace mtk
