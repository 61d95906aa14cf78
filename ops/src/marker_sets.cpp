#include <mtk/ops/marker_sets.hpp>

#include <mtk/error.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace mtk {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

// Each marker the centres use, with the other spellings that stand for it (CMU's waist
// markers for the pelvis ones).
struct Wanted {
  const char* role;
  std::vector<const char*> spellings;
};

const std::vector<Wanted>& plug_in_gait() {
  static const std::vector<Wanted> all = {
      {"LASI", {"LASI", "LFWT"}},
      {"RASI", {"RASI", "RFWT"}},
      {"LPSI", {"LPSI", "LBWT", "SACR"}},
      {"RPSI", {"RPSI", "RBWT", "SACR"}},
      {"LKNE", {"LKNE"}},
      {"RKNE", {"RKNE"}},
      {"LANK", {"LANK"}},
      {"RANK", {"RANK"}},
      {"LTOE", {"LTOE"}},
      {"RTOE", {"RTOE"}},
      {"LSHO", {"LSHO"}},
      {"RSHO", {"RSHO"}},
      {"LELB", {"LELB"}},
      {"RELB", {"RELB"}},
      {"LWRA", {"LWRA"}},
      {"LWRB", {"LWRB"}},
      {"RWRA", {"RWRA"}},
      {"RWRB", {"RWRB"}},
      {"LFIN", {"LFIN"}},
      {"RFIN", {"RFIN"}},
      {"C7", {"C7"}},
      {"T10", {"T10"}},
      {"CLAV", {"CLAV"}},
      {"STRN", {"STRN"}},
      {"LFHD", {"LFHD"}},
      {"RFHD", {"RFHD"}},
      {"LBHD", {"LBHD"}},
      {"RBHD", {"RBHD"}},
  };
  return all;
}

// A label without its subject prefix ("Justin:LASI"), upper case.
std::string bare(const std::string& label) {
  std::string out = label.substr(label.rfind(':') == std::string::npos ? 0 : label.rfind(':') + 1);
  for (char& c : out)
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  return out;
}

// Role -> marker index, and the roles not found.
std::map<std::string, int> find_roles(const std::vector<std::string>& names, std::vector<std::string>& missing) {
  std::map<std::string, int> index;
  for (std::size_t k = 0; k < names.size(); ++k) index.emplace(bare(names[k]), static_cast<int>(k));
  std::map<std::string, int> roles;
  for (const Wanted& w : plug_in_gait()) {
    int found = -1;
    for (const char* s : w.spellings)
      if (auto it = index.find(s); it != index.end()) {
        found = it->second;
        break;
      }
    if (found < 0)
      missing.push_back(w.role);
    else
      roles[w.role] = found;
  }
  return roles;
}

double median(std::vector<double> values) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }), values.end());
  if (values.empty()) return nan;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2), values.end());
  return values[values.size() / 2];
}

// `v` with its component along the unit `axis` removed, normalised (NaN if either is).
Vec3 normal_part(const Vec3& v, const Vec3& axis) {
  const Vec3 u = v - v.dot(axis) * axis;
  return u / u.norm();
}

Vec3 unit(const Vec3& v) { return v / v.norm(); }

}  // namespace

std::vector<std::string> marker_set_names() { return {"plug-in-gait"}; }

std::string detect_marker_set(const std::vector<std::string>& names, std::vector<std::string>* missing) {
  std::vector<std::string> lacking;
  find_roles(names, lacking);
  if (missing) *missing = lacking;
  return lacking.empty() ? "plug-in-gait" : "";
}

JointCentres joint_centres(const Clip& clip, const std::string& set, double marker_radius_mm, const std::string& source) {
  const std::vector<std::string> known = marker_set_names();
  if (std::find(known.begin(), known.end(), set) == known.end())
    throw Error(ErrorCode::usage, "unknown marker set '" + set + "' (known: plug-in-gait, which reads CMU's 41 markers too)");
  std::vector<std::string> missing;
  const std::map<std::string, int> roles = find_roles(clip.markers.names, missing);
  if (!missing.empty()) {
    std::string list;
    for (const std::string& m : missing) list += (list.empty() ? "" : ", ") + m;
    throw Error(ErrorCode::bad_input, "the markers are not a full Plug-in Gait or CMU set: " + list + " missing",
                SourceLocation{source, 0, 0});
  }
  const int frames = clip.motion.frame_count();
  const double mm = 0.001 / clip.metadata.metres_per_unit;  // one millimetre in the clip's unit
  const double radius = marker_radius_mm * mm;
  auto at = [&](int f, const char* role) { return clip.markers.at(f, static_cast<std::size_t>(roles.at(role))); };

  // Trial-wide sizes: pelvis width and depth, leg and upper arm lengths, shoulder width.
  std::vector<double> widths, depths, shoulders;
  for (int f = 0; f < frames; ++f) {
    widths.push_back((at(f, "LASI") - at(f, "RASI")).norm());
    depths.push_back((0.5 * (at(f, "LASI") + at(f, "RASI")) - 0.5 * (at(f, "LPSI") + at(f, "RPSI"))).norm());
    shoulders.push_back((at(f, "LSHO") - at(f, "RSHO")).norm());
  }
  const double pelvis_width = median(widths), pelvis_depth = median(depths), shoulder_width = median(shoulders);
  if (!std::isfinite(pelvis_width) || !std::isfinite(pelvis_depth) || !std::isfinite(shoulder_width))
    throw Error(ErrorCode::bad_input, "the pelvis or shoulder markers are never all seen in the same frame", SourceLocation{source, 0, 0});

  JointCentres out;
  out.layout.names = {"pelvis",      "left_hip",   "left_knee",      "left_ankle",  "left_foot",   "right_hip",     "right_knee",
                      "right_ankle", "right_foot", "spine",          "neck",        "head",        "left_shoulder", "left_elbow",
                      "left_wrist",  "left_hand",  "right_shoulder", "right_elbow", "right_wrist", "right_hand"};
  out.layout.parents = {-1, 0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 10, 10, 12, 13, 14, 10, 16, 17, 18};
  const std::size_t joints = out.layout.names.size();
  out.positions.assign(static_cast<std::size_t>(frames) * joints, Vec3::Constant(nan));

  // Hip centres first (the legs' lengths need them), then everything else.
  std::vector<Vec3> hips(static_cast<std::size_t>(frames) * 2);
  std::vector<Vec3> lateral(static_cast<std::size_t>(frames));
  std::vector<double> legs, upper_arms;
  for (int f = 0; f < frames; ++f) {
    const Vec3 front = 0.5 * (at(f, "LASI") + at(f, "RASI")), back = 0.5 * (at(f, "LPSI") + at(f, "RPSI"));
    const Vec3 y = unit(at(f, "LASI") - at(f, "RASI"));
    const Vec3 x = normal_part(front - back, y);
    const Vec3 z = x.cross(y);
    const double forward = (-0.24 * pelvis_depth - 9.9 * mm), up = (-0.30 * pelvis_width - 10.9 * mm),
                 side = (0.33 * pelvis_width + 7.3 * mm);
    hips[2 * static_cast<std::size_t>(f)] = front + forward * x + up * z + side * y;
    hips[2 * static_cast<std::size_t>(f) + 1] = front + forward * x + up * z - side * y;
    lateral[static_cast<std::size_t>(f)] = y;
    for (int s = 0; s < 2; ++s) {
      const char* knee = s == 0 ? "LKNE" : "RKNE";
      const char* ankle = s == 0 ? "LANK" : "RANK";
      legs.push_back((hips[2 * static_cast<std::size_t>(f) + static_cast<std::size_t>(s)] - at(f, knee)).norm() +
                     (at(f, knee) - at(f, ankle)).norm());
      upper_arms.push_back((at(f, s == 0 ? "LSHO" : "RSHO") - at(f, s == 0 ? "LELB" : "RELB")).norm());
    }
  }
  const double leg = median(legs), upper_arm = median(upper_arms);
  const double knee_offset = radius + 0.5 * 0.11 * leg, ankle_offset = radius + 0.5 * 0.075 * leg;
  const double elbow_offset = radius + 0.5 * 0.2 * upper_arm;

  for (int f = 0; f < frames; ++f) {
    Vec3* p = out.positions.data() + static_cast<std::size_t>(f) * joints;
    const Vec3 y = lateral[static_cast<std::size_t>(f)];
    const Vec3 spine = 0.5 * (at(f, "T10") + at(f, "STRN")), neck = 0.5 * (at(f, "C7") + at(f, "CLAV"));
    const Vec3 thorax_up = unit(neck - spine);
    for (int s = 0; s < 2; ++s) {
      const bool left = s == 0;
      const Vec3 inward = left ? Vec3(-y) : y;  // toward the body's middle
      const Vec3 hip = hips[2 * static_cast<std::size_t>(f) + static_cast<std::size_t>(s)];
      const Vec3 knee_marker = at(f, left ? "LKNE" : "RKNE"), ankle_marker = at(f, left ? "LANK" : "RANK");
      const Vec3 knee = knee_marker + knee_offset * normal_part(inward, unit(hip - knee_marker));
      const Vec3 ankle = ankle_marker + ankle_offset * normal_part(inward, unit(knee - ankle_marker));
      const std::size_t base = left ? 1 : 5;
      p[base] = hip;
      p[base + 1] = knee;
      p[base + 2] = ankle;
      p[base + 3] = at(f, left ? "LTOE" : "RTOE");

      const Vec3 shoulder = at(f, left ? "LSHO" : "RSHO") - 0.12 * shoulder_width * thorax_up;
      const Vec3 elbow_marker = at(f, left ? "LELB" : "RELB");
      const Vec3 elbow = elbow_marker + elbow_offset * normal_part(unit(neck - elbow_marker), unit(shoulder - elbow_marker));
      const std::size_t arm = left ? 12 : 16;
      p[arm] = shoulder;
      p[arm + 1] = elbow;
      p[arm + 2] = 0.5 * (at(f, left ? "LWRA" : "RWRA") + at(f, left ? "LWRB" : "RWRB"));
      p[arm + 3] = at(f, left ? "LFIN" : "RFIN");
    }
    p[0] = 0.5 * (p[1] + p[5]);
    p[9] = spine;
    p[10] = neck;
    p[11] = 0.25 * (at(f, "LFHD") + at(f, "RFHD") + at(f, "LBHD") + at(f, "RBHD"));
    // One missing coordinate makes the whole centre a gap, which the solve fills in time.
    for (std::size_t j = 0; j < joints; ++j)
      if (!p[j].allFinite()) p[j] = Vec3::Constant(nan);
  }
  return out;
}

Clip skeleton_from_markers(Clip clip, const std::string& set, double marker_radius_mm, const std::string& source, PositionsFit* fit) {
  JointCentres centres = joint_centres(clip, set, marker_radius_mm, source);
  const int frames = clip.motion.frame_count();
  fill_missing_positions(centres.positions, frames, centres.layout.names, source);
  Clip solved = clip_from_positions(centres.positions, frames, centres.layout, clip.motion.frame_rate, source, fit);
  clip.skeleton = std::move(solved.skeleton);
  clip.motion = std::move(solved.motion);
  return clip;
}

}  // namespace mtk
