#pragma once
// Foot contacts: which joints stand on the ground at each frame, from their height and
// speed, with hysteresis and a minimum duration so a contact neither flickers nor splits.

#include <mtk/clip.hpp>

#include <string>
#include <vector>

namespace mtk {

struct ContactSettings {
  // Joints to test ("joint" or "joint@end" for its End Site); empty: the feet the retarget
  // map `map` finds (ankles and toes: LeftFoot, LeftToeBase, RightFoot, RightToeBase).
  std::vector<std::string> joints;
  std::string map = "auto";
  double height = 0.05;         // metres above the joint's own ground level (its low within half a second)
  double speed = 0.75;          // metres per second (a heel strike's ankle still moves at ~0.8)
  double hysteresis = 1.5;      // a contact lasts while height and speed stay under threshold x this
  double min_duration = 0.067;  // seconds: shorter contacts are dropped, shorter gaps filled
};

// Contacts of the clip's joints, named as the skeleton names them. The ground level of a
// joint is the lowest it gets within half a second (an ankle stands higher than a toe; the
// floor need not be at 0, nor level). Throws Error(usage) for an unknown joint and Error(bad_input)
// when the map finds no feet.
Contacts detect_contacts(const Clip& clip, const ContactSettings& settings = {});

// The same rule on tracks already at hand: `positions` holds frames x n world positions in
// metres (frame-major), `rate` frames per second. Flags as Contacts::flags lays them out.
std::vector<unsigned char> contact_flags(const std::vector<Vec3>& positions, std::size_t n, UpAxis up, double rate,
                                         const ContactSettings& settings = {});

// Runs of `value` (0: gaps, 1: contacts) shorter than `frames` become the other value; a
// gap is filled only between two contacts, not at the clip's ends.
void remove_short_runs(std::vector<unsigned char>& flags, unsigned char value, int frames);

}  // namespace mtk
