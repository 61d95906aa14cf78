#include <mtk/clip.hpp>
#include <mtk/error.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string_view>
#include <unordered_set>

namespace mtk {

const char* to_string(UpAxis up) { return up == UpAxis::y ? "Y" : "Z"; }

Contacts Contacts::slice(int begin, int end) const {
  Contacts out{joints, {}};
  const std::size_t n = joints.size();
  out.flags.assign(flags.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(begin) * n),
                   flags.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(end) * n));
  return out;
}

Markers Markers::slice(int begin, int end) const {
  Markers out{names, descriptions, {}};
  const std::size_t n = names.size();
  out.positions.assign(positions.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(begin) * n),
                       positions.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(end) * n));
  return out;
}

namespace {

void add_marker_problems(const Clip& clip, std::vector<std::string>& out) {
  const Markers& markers = clip.markers;
  const std::size_t frames = static_cast<std::size_t>(clip.motion.frame_count());
  if (markers.positions.size() != frames * markers.count()) {
    out.push_back("markers hold " + std::to_string(markers.positions.size()) + " positions, not " + std::to_string(frames) + " frames x " +
                  std::to_string(markers.count()) + " markers");
    return;
  }
  if (!markers.descriptions.empty() && markers.descriptions.size() != markers.count())
    out.push_back("markers have " + std::to_string(markers.descriptions.size()) + " descriptions for " + std::to_string(markers.count()) +
                  " names");
  std::unordered_set<std::string_view> names;
  for (std::size_t k = 0; k < markers.count(); ++k) {
    if (markers.names[k].empty()) out.push_back("marker " + std::to_string(k) + " has no name");
    if (!names.insert(markers.names[k]).second)
      out.push_back("marker " + std::to_string(k) + " '" + markers.names[k] + "': duplicate name");
  }
  // A gap is NaN in all three coordinates; anything else must be a finite length.
  for (std::size_t i = 0; i < markers.positions.size(); ++i) {
    const Vec3& p = markers.positions[i];
    const bool gap = std::isnan(p.x()) && std::isnan(p.y()) && std::isnan(p.z());
    if (gap) continue;
    if (!p.allFinite() || p.cwiseAbs().maxCoeff() > max_length_value) {
      out.push_back("frame " + std::to_string(i / markers.count()) + ", marker '" + markers.names[i % markers.count()] + "': position is " +
                    (p.allFinite() ? "beyond " + max_length_text() : std::string("not finite (a gap is NaN in all three)")));
      return;
    }
  }
}

}  // namespace

std::vector<std::string> problems(const Clip& clip) {
  const Skeleton& skeleton = clip.skeleton;
  const Motion& motion = clip.motion;
  std::vector<std::string> out = skeleton.problems();
  // Markers alone make a clip: a capture before any skeleton is solved from it.
  if (!clip.has_skeleton() && !clip.markers.empty()) std::erase(out, std::string("skeleton has no joints"));
  if (!clip.markers.empty()) add_marker_problems(clip, out);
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
