#include <mtk/clip.hpp>
#include <mtk/error.hpp>

#include <cmath>
#include <cstdio>

namespace mtk {

const char* to_string(UpAxis up) { return up == UpAxis::y ? "Y" : "Z"; }

Contacts Contacts::slice(int begin, int end) const {
  Contacts out{joints, {}};
  const std::size_t n = joints.size();
  out.flags.assign(flags.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(begin) * n),
                   flags.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(end) * n));
  return out;
}

std::vector<std::string> problems(const Clip& clip) {
  const Skeleton& skeleton = clip.skeleton;
  const Motion& motion = clip.motion;
  std::vector<std::string> out = skeleton.problems();
  if (!(motion.frame_rate > 0) || !std::isfinite(motion.frame_rate))
    out.push_back("frame rate must be positive and finite");
  else if (motion.frame_rate < min_frame_rate || motion.frame_rate > max_frame_rate) {
    char text[160];
    std::snprintf(text, sizeof text, "frame rate %g fps is outside %g-%g fps (no motion is sampled so; frame times would overflow)",
                  motion.frame_rate, min_frame_rate, max_frame_rate);
    out.push_back(text);
  }
  if (!(clip.metadata.metres_per_unit > 0) || !std::isfinite(clip.metadata.metres_per_unit))
    out.push_back("length unit must be positive and finite");
  if (motion.joint_count() != skeleton.size()) {
    out.push_back("motion has " + std::to_string(motion.joint_count()) + " joints, skeleton " + std::to_string(skeleton.size()));
    return out;
  }
  for (int j : motion.translated_joints())
    if (j < 0 || j >= skeleton.size()) out.push_back("translation track for joint " + std::to_string(j) + " outside the skeleton");
  // Report only the first bad value of each kind, with its frame and joint, so a corrupt
  // clip gives a short, useful message.
  bool bad_rotation = false;
  for (int f = 0; f < motion.frame_count() && !bad_rotation; ++f) {
    for (int j = 0; j < motion.joint_count(); ++j) {
      const Quat& q = motion.rotation(f, j);
      if (!q.coeffs().allFinite() || std::abs(q.squaredNorm() - 1.0) > 1e-6) {
        out.push_back("frame " + std::to_string(f) + ", joint '" + skeleton[j].name + "': rotation is not a finite unit quaternion");
        bad_rotation = true;
        break;
      }
    }
  }
  if (!clip.contacts.empty() && clip.contacts.flags.size() != static_cast<std::size_t>(motion.frame_count()) * clip.contacts.joints.size())
    out.push_back("contacts hold " + std::to_string(clip.contacts.flags.size()) + " flags, not " + std::to_string(motion.frame_count()) +
                  " frames x " + std::to_string(clip.contacts.joints.size()) + " joints");
  const std::size_t tracks = motion.translated_joints().size();
  for (int f = 0; f < motion.frame_count(); ++f) {
    bool bad = false;
    for (std::size_t t = 0; t < tracks; ++t) {
      const Vec3& v = motion.translation(f, static_cast<int>(t));
      if (!v.allFinite() || v.cwiseAbs().maxCoeff() > max_length_value) {
        out.push_back("frame " + std::to_string(f) + ", joint '" + skeleton[motion.translated_joints()[t]].name + "': translation is " +
                      (v.allFinite() ? "beyond " + max_length_text() : std::string("not finite")));
        bad = true;
        break;
      }
    }
    if (bad) break;
  }
  return out;
}

void validate(const Clip& clip, const std::string& what) {
  std::vector<std::string> found = problems(clip);
  if (found.empty()) return;
  std::string message = "invalid clip: " + found.front();
  if (found.size() > 1) message += " (and " + std::to_string(found.size() - 1) + " more)";
  throw Error(ErrorCode::bad_input, message, SourceLocation{what, 0, 0});
}

}  // namespace mtk
