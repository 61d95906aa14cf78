#include "layouts.hpp"

#include <mtk/error.hpp>
#include <mtk/ops/smpl_rig.hpp>

#include <algorithm>
#include <functional>

namespace mtk::positions {
namespace {

Layout smpl_layout(const char* name, const char* description, double fps, std::size_t joints) {
  return {name, description, fps, smpl::joint_names(joints), smpl::parents(joints), {}, false};
}

const std::vector<Layout>& layouts() {
  static const std::vector<Layout> all = {
      smpl_layout("smpl22", "HumanML3D / MDM / T2M: SMPL's first 22 joints, 20 fps", 20, 22),
      smpl_layout("smpl24", "SMPL's 24 joints (AMASS, VIBE, 4DHumans joint outputs), 30 fps", 30, 24),
      smpl_layout("smplh52", "SMPL-H / SMPL+H 52 (AMASS with hands, MANO fingers), 30 fps", 30, 52),
      // Human3.6M's 17-joint subset as VideoPose3D and most 3D pose estimators write it.
      {"h36m17",
       "Human3.6M 17 (VideoPose3D, MotionBERT, most 3D pose lifters), 50 fps",
       50,
       {"hip", "right_hip", "right_knee", "right_foot", "left_hip", "left_knee", "left_foot", "spine", "thorax", "neck", "head",
        "left_shoulder", "left_elbow", "left_wrist", "right_shoulder", "right_elbow", "right_wrist"},
       {-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 9, 8, 11, 12, 8, 14, 15},
       {},
       false},
      // COCO's 17 keypoints have no pelvis or neck: the midpoints of the hips and of the
      // shoulders stand in (17 and 18).
      {"coco17",
       "COCO 17 keypoints (ViTPose, RTMPose, YOLO-pose lifted to 3D), 30 fps; pelvis and neck added as midpoints",
       30,
       {"nose", "left_eye", "right_eye", "left_ear", "right_ear", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
        "left_wrist", "right_wrist", "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle"},
       {18, 0, 0, 0, 0, 18, 18, 5, 6, 7, 8, 17, 17, 11, 12, 13, 14},
       {{"pelvis", 11, 12, -1}, {"neck", 5, 6, 17}},
       true},
      // MediaPipe BlazePose's 33 landmarks (pose_world_landmarks); pelvis and neck as for COCO.
      {"blazepose33",
       "MediaPipe BlazePose 33 landmarks, 30 fps; pelvis and neck added as midpoints",
       30,
       {"nose",        "left_eye_inner", "left_eye",    "left_eye_outer",  "right_eye_inner", "right_eye",      "right_eye_outer",
        "left_ear",    "right_ear",      "mouth_left",  "mouth_right",     "left_shoulder",   "right_shoulder", "left_elbow",
        "right_elbow", "left_wrist",     "right_wrist", "left_pinky",      "right_pinky",     "left_index",     "right_index",
        "left_thumb",  "right_thumb",    "left_hip",    "right_hip",       "left_knee",       "right_knee",     "left_ankle",
        "right_ankle", "left_heel",      "right_heel",  "left_foot_index", "right_foot_index"},
       {34, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 34, 34, 11, 12, 13, 14, 15, 16, 15, 16, 15, 16, 33, 33, 23, 24, 25, 26, 27, 28, 27, 28},
       {{"pelvis", 23, 24, -1}, {"neck", 11, 12, 33}},
       true},
      // OpenPose BODY_25, its own tree (MidHip the root).
      {"body25",
       "OpenPose BODY_25, 30 fps",
       30,
       {"nose",       "neck",          "right_shoulder",  "right_elbow", "right_wrist", "left_shoulder", "left_elbow",
        "left_wrist", "mid_hip",       "right_hip",       "right_knee",  "right_ankle", "left_hip",      "left_knee",
        "left_ankle", "right_eye",     "left_eye",        "right_ear",   "left_ear",    "left_big_toe",  "left_small_toe",
        "left_heel",  "right_big_toe", "right_small_toe", "right_heel"},
       {1, 8, 1, 2, 3, 1, 5, 6, -1, 8, 9, 10, 8, 12, 13, 0, 0, 15, 16, 14, 14, 14, 11, 11, 11},
       {},
       true},
      // Kinect v2 (Azure Kinect's predecessor) body tracking, JointType order; SpineShoulder
      // (20) comes after the joints hanging from it.
      {"kinect25",
       "Microsoft Kinect v2 body tracking, 30 fps",
       30,
       {"spine_base",    "spine_mid",      "neck",           "head",        "shoulder_left", "elbow_left", "wrist_left",
        "hand_left",     "shoulder_right", "elbow_right",    "wrist_right", "hand_right",    "hip_left",   "knee_left",
        "ankle_left",    "foot_left",      "hip_right",      "knee_right",  "ankle_right",   "foot_right", "spine_shoulder",
        "hand_tip_left", "thumb_left",     "hand_tip_right", "thumb_right"},
       {-1, 0, 20, 2, 20, 4, 5, 6, 20, 8, 9, 10, 0, 12, 13, 14, 0, 16, 17, 18, 1, 7, 6, 11, 10},
       {},
       false},
  };
  return all;
}

}  // namespace

std::string layout_names() {
  std::string out;
  for (const Layout& l : layouts()) out += (out.empty() ? "" : ", ") + l.name;
  return out;
}

Layout find_layout(const std::string& wanted, int columns, const std::string& source) {
  if (wanted != "auto") {
    for (const Layout& l : layouts())
      if (l.name == wanted) {
        if (static_cast<int>(l.names.size()) != columns)
          throw Error(ErrorCode::bad_input,
                      "layout " + l.name + " has " + std::to_string(l.names.size()) + " joints, the array " + std::to_string(columns),
                      SourceLocation{source, 0, 0});
        return l;
      }
    throw Error(ErrorCode::usage, "unknown layout '" + wanted + "' (" + layout_names() + ")", SourceLocation{source, 0, 0});
  }
  std::vector<const Layout*> fitting;
  for (const Layout& l : layouts())
    if (static_cast<int>(l.names.size()) == columns) fitting.push_back(&l);
  if (fitting.size() == 1) return *fitting[0];
  if (fitting.empty())
    throw Error(ErrorCode::bad_input,
                "no layout has " + std::to_string(columns) + " joints (" + layout_names() +
                    "): name one with --opt layout=, or write a .npz with parents and joint_names",
                SourceLocation{source, 0, 0});
  std::string names;
  for (const Layout* l : fitting) names += (names.empty() ? "" : " and ") + l->name;
  throw Error(ErrorCode::bad_input,
              std::to_string(columns) + " joints fit " + names + ": name one with --opt layout=", SourceLocation{source, 0, 0});
}

OrderedLayout order_layout(const Layout& layout, const std::string& source) {
  auto fail = [&](const std::string& why) { return Error(ErrorCode::bad_input, why, SourceLocation{source, 0, 0}); };
  const int columns = static_cast<int>(layout.names.size());
  const int all = columns + static_cast<int>(layout.midpoints.size());
  if (static_cast<int>(layout.parents.size()) != columns) throw fail("the layout has not one parent per joint");
  auto parent_of = [&](int k) {
    return k < columns ? layout.parents[static_cast<std::size_t>(k)] : layout.midpoints[static_cast<std::size_t>(k - columns)].parent;
  };
  std::vector<std::vector<int>> children(static_cast<std::size_t>(all));
  int root = -1;
  for (int k = 0; k < all; ++k) {
    const int p = parent_of(k);
    const std::string& name =
        k < columns ? layout.names[static_cast<std::size_t>(k)] : layout.midpoints[static_cast<std::size_t>(k - columns)].name;
    if (p < 0) {
      if (root >= 0)
        throw fail("the joints " + (root < columns ? layout.names[static_cast<std::size_t>(root)] : std::string("?")) + " and " + name +
                   " both have no parent: positions need one tree");
      root = k;
    } else if (p >= all || p == k) {
      throw fail("joint " + name + " has parent " + std::to_string(p) + ", which is not another joint of the " + std::to_string(all));
    } else {
      children[static_cast<std::size_t>(p)].push_back(k);
    }
  }
  if (root < 0) throw fail("no joint is the root (parent -1)");
  OrderedLayout ordered;
  std::vector<int> stack = {root}, place(static_cast<std::size_t>(all), -1);
  while (!stack.empty()) {
    const int k = stack.back();
    stack.pop_back();
    OrderedJoint joint;
    const int p = parent_of(k);
    joint.parent = p < 0 ? -1 : place[static_cast<std::size_t>(p)];
    if (k < columns) {
      joint.name = layout.names[static_cast<std::size_t>(k)];
      joint.column = k;
    } else {
      const Midpoint& m = layout.midpoints[static_cast<std::size_t>(k - columns)];
      joint.name = m.name, joint.a = m.a, joint.b = m.b;
    }
    place[static_cast<std::size_t>(k)] = static_cast<int>(ordered.joints.size());
    ordered.joints.push_back(std::move(joint));
    const auto& kids = children[static_cast<std::size_t>(k)];
    for (auto it = kids.rbegin(); it != kids.rend(); ++it) stack.push_back(*it);
  }
  if (static_cast<int>(ordered.joints.size()) != all)
    throw fail("the joints' parents do not make one tree (a loop, or joints cut off from the root)");
  return ordered;
}

std::vector<Vec3> ordered_positions(const OrderedLayout& ordered, const std::vector<Vec3>& points, int frames, int columns) {
  const std::size_t n = ordered.joints.size();
  std::vector<Vec3> out(static_cast<std::size_t>(frames) * n);
  for (std::size_t f = 0; f < static_cast<std::size_t>(frames); ++f) {
    const Vec3* row = points.data() + f * static_cast<std::size_t>(columns);
    for (std::size_t j = 0; j < n; ++j) {
      const OrderedJoint& joint = ordered.joints[j];
      out[f * n + j] = joint.column >= 0 ? row[joint.column] : Vec3(0.5 * (row[joint.a] + row[joint.b]));
    }
  }
  return out;
}

double typical_bone_length(const std::vector<Vec3>& positions, int frames, const std::vector<int>& parents) {
  const std::size_t n = parents.size();
  std::vector<double> lengths;
  const std::size_t step = std::max<std::size_t>(1, static_cast<std::size_t>(frames) / 64);  // a sample of frames is enough
  for (std::size_t f = 0; f < static_cast<std::size_t>(frames); f += step)
    for (std::size_t j = 1; j < n; ++j)
      lengths.push_back((positions[f * n + j] - positions[f * n + static_cast<std::size_t>(parents[j])]).norm());
  if (lengths.empty()) return 0;
  std::nth_element(lengths.begin(), lengths.begin() + static_cast<std::ptrdiff_t>(lengths.size() / 2), lengths.end());
  return lengths[lengths.size() / 2];
}

}  // namespace mtk::positions
