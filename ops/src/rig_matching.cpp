// Matching an unknown skeleton onto the feature rig from its shape, with names as hints.
//
// The rest pose decides the structure, so that unnamed joints (glTF nodes) and unfamiliar
// names work alike: the legs are the two chains that end lowest, the head chain the one
// that ends highest, the hips where they meet, the arms the two long branches off the
// spine. Within a limb the knee or elbow is where the two longest consecutive bones meet
// (so clavicles, hip joints and twist bones are skipped), unless a name on the chain says
// knee or elbow. Left and right come from names where they say so, else from the rest
// pose: the toes point forward.
#include <mtk/fk.hpp>
#include <mtk/ops/feature_rig.hpp>
#include <mtk/ops/retarget.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <optional>

namespace mtk {

namespace {

using namespace feature_rig;

// A point of the rest pose: a joint, or a joint's End Site.
struct Point {
  int joint = -1;
  bool end_site = false;
  Vec3 position = Vec3::Zero();
};

// "mixamorig:LeftUpLeg" -> left, up, leg; "CC_Base_L_Thigh" -> cc, base, l, thigh.
std::vector<std::string> name_tokens(const std::string& full) {
  const std::size_t colon = full.rfind(':');
  const std::string name = colon == std::string::npos ? full : full.substr(colon + 1);
  std::vector<std::string> tokens;
  std::string current;
  auto flush = [&] {
    if (!current.empty()) tokens.push_back(current);
    current.clear();
  };
  for (std::size_t i = 0; i < name.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(name[i]);
    if (!std::isalnum(c)) {
      flush();
      continue;
    }
    const bool upper = std::isupper(c);
    const bool after_lower = i > 0 && std::islower(static_cast<unsigned char>(name[i - 1]));
    const bool before_lower = i + 1 < name.size() && std::islower(static_cast<unsigned char>(name[i + 1]));
    const bool after_upper = i > 0 && std::isupper(static_cast<unsigned char>(name[i - 1]));
    if (upper && (after_lower || (after_upper && before_lower))) flush();
    if (std::isdigit(c) && !current.empty() && !std::isdigit(static_cast<unsigned char>(current.back()))) flush();
    current += static_cast<char>(std::tolower(c));
  }
  flush();
  return tokens;
}

bool has_token(const std::vector<std::string>& tokens, std::initializer_list<const char*> words) {
  for (const auto& t : tokens)
    for (const char* w : words)
      if (t == w) return true;
  return false;
}

// +1 left, -1 right, 0 unknown. CMU's ASF writes the side as a one-letter prefix of a bone
// word ("lfemur", "rtibia").
// Whether the name, lower-cased and without a namespace, contains one of the words
// ("LeftForeArm" and "lradius" both say forearm).
bool names_any(const std::string& full, std::initializer_list<const char*> words) {
  const std::size_t colon = full.rfind(':');
  std::string name = colon == std::string::npos ? full : full.substr(colon + 1);
  for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const char* w : words)
    if (name.find(w) != std::string::npos) return true;
  return false;
}

int name_side(const std::string& name) {
  const auto tokens = name_tokens(name);
  if (has_token(tokens, {"left", "l"})) return 1;
  if (has_token(tokens, {"right", "r"})) return -1;
  static const char* const bone_words[] = {"femur", "tibia", "foot",     "toes",     "toe",      "humerus",       "radius",
                                           "wrist", "hand",  "clavicle", "hipjoint", "fingers",  "thumb",         "thigh",
                                           "shin",  "shldr", "forearm",  "collar",   "shoulder", "shoulderjoint", "hip",
                                           "knee",  "ankle", "elbow",    "arm",      "leg"};
  for (const auto& t : tokens)
    if (t.size() > 2 && (t[0] == 'l' || t[0] == 'r'))
      for (const char* w : bone_words)
        if (t.compare(1, std::string::npos, w) == 0) return t[0] == 'l' ? 1 : -1;
  return 0;
}

struct Shape {
  const Skeleton& skeleton;
  std::vector<Vec3> rest;
  Vec3 up;

  double height_of(const Vec3& p) const { return p.dot(up); }

  std::vector<int> path_from(int ancestor, int joint) const {  // ancestor excluded, joint included
    std::vector<int> path;
    for (int j = joint; j >= 0 && j != ancestor; j = skeleton[j].parent) path.push_back(j);
    std::reverse(path.begin(), path.end());
    return path;
  }
  bool is_ancestor(int ancestor, int joint) const {
    for (int j = joint; j >= 0; j = skeleton[j].parent)
      if (j == ancestor) return true;
    return false;
  }
  int common_ancestor(int a, int b) const {
    for (int j = a; j >= 0; j = skeleton[j].parent)
      if (is_ancestor(j, b)) return j;
    return -1;
  }
};

std::string source_name(const Skeleton& skeleton, const Point& p) { return skeleton[p.joint].name + (p.end_site ? "@end" : ""); }

// A limb's chain from its branch point (pts[0]) to its far end: the two longest
// consecutive bones give (upper, lower, end joint); `hint` names a lower joint (knee, elbow)
// that wins when it fits.
struct Limb {
  int upper = -1, lower = -1, end = -1;
  std::optional<Point> tip;  // the joint after `end` (toes), or its End Site
};

std::optional<Limb> limb_along(const Shape& shape, const std::vector<Point>& pts, std::initializer_list<const char*> hint) {
  const int n = static_cast<int>(pts.size());
  auto length = [&](int k) { return (pts[static_cast<std::size_t>(k + 1)].position - pts[static_cast<std::size_t>(k)].position).norm(); };
  auto is_joint = [&](int k) { return k < n && !pts[static_cast<std::size_t>(k)].end_site; };
  int best = -1;
  double best_length = 0;
  for (int k = 1; k + 2 < n; ++k) {
    if (!is_joint(k) || !is_joint(k + 1) || !is_joint(k + 2)) continue;
    const double l = length(k) + length(k + 1);
    if (l > best_length + 1e-9) best = k, best_length = l;
  }
  for (int k = 1; k + 2 < n; ++k)
    if (is_joint(k) && is_joint(k + 1) && is_joint(k + 2) &&
        names_any(shape.skeleton[pts[static_cast<std::size_t>(k + 1)].joint].name, hint))
      best = k;
  if (best < 0) return std::nullopt;
  Limb limb;
  limb.upper = pts[static_cast<std::size_t>(best)].joint;
  limb.lower = pts[static_cast<std::size_t>(best + 1)].joint;
  limb.end = pts[static_cast<std::size_t>(best + 2)].joint;
  if (best + 3 < n)
    limb.tip = pts[static_cast<std::size_t>(best + 3)];
  else if (shape.skeleton[limb.end].end_site)
    limb.tip = Point{limb.end, true, Vec3::Zero()};
  return limb;
}

}  // namespace

namespace {

// Positions of a pose: the rest pose (frame < 0) or a frame's.
struct Pose {
  std::vector<Vec3> joints;
  std::vector<Vec3> end_sites;  // per joint; a joint without one has its own position
};
Pose pose_of(const Clip& clip, int frame) {
  const Skeleton& skeleton = clip.skeleton;
  Pose pose;
  if (frame < 0) {
    pose.joints = rest_positions(skeleton);
    for (int j = 0; j < skeleton.size(); ++j)
      pose.end_sites.push_back(pose.joints[static_cast<std::size_t>(j)] + skeleton[j].end_site.value_or(Vec3::Zero()));
    return pose;
  }
  std::vector<Quat> rotations(static_cast<std::size_t>(skeleton.size()));
  pose.joints.resize(static_cast<std::size_t>(skeleton.size()));
  world_pose(skeleton, clip.motion, frame, rotations, pose.joints);
  for (int j = 0; j < skeleton.size(); ++j)
    pose.end_sites.push_back(pose.joints[static_cast<std::size_t>(j)] +
                             rotations[static_cast<std::size_t>(j)] * skeleton[j].end_site.value_or(Vec3::Zero()));
  return pose;
}

std::optional<JointMap> match_in_pose(const Skeleton& skeleton, const Pose& pose, UpAxis up_axis, std::string* why_not) {
  auto fail = [&](const std::string& why) -> std::optional<JointMap> {
    if (why_not) *why_not = why;
    return std::nullopt;
  };
  if (skeleton.size() < 8) return fail("too few joints (" + std::to_string(skeleton.size()) + ") for legs, spine and arms");
  Shape shape{skeleton, pose.joints, up_axis == UpAxis::z ? Vec3::UnitZ() : Vec3::UnitY()};

  // The leaves of the rest pose: joints without children and End Sites.
  std::vector<Point> leaves;
  double lowest = 1e300, highest = -1e300;
  for (int j = 0; j < skeleton.size(); ++j) {
    const Vec3 p = shape.rest[static_cast<std::size_t>(j)];
    lowest = std::min(lowest, shape.height_of(p)), highest = std::max(highest, shape.height_of(p));
    if (skeleton[j].end_site) {
      const Vec3 e = pose.end_sites[static_cast<std::size_t>(j)];
      leaves.push_back({j, true, e});
      lowest = std::min(lowest, shape.height_of(e)), highest = std::max(highest, shape.height_of(e));
    } else if (skeleton.children(j).empty()) {
      leaves.push_back({j, false, p});
    }
  }
  const double height = highest - lowest;
  if (!(height > 0)) return fail("the rest pose has no height along the up axis");
  auto by_height = [&](const Point& a, const Point& b) { return shape.height_of(a.position) < shape.height_of(b.position); };
  std::sort(leaves.begin(), leaves.end(), by_height);

  // Feet: the lowest leaf, and the lowest one whose branch point with it is well above it.
  const Point foot_a = leaves.front();
  std::optional<Point> foot_b;
  for (const Point& p : leaves) {
    const int meet = shape.common_ancestor(p.joint, foot_a.joint);
    if (meet >= 0 && meet != p.joint && meet != foot_a.joint &&
        shape.height_of(shape.rest[static_cast<std::size_t>(meet)]) - shape.height_of(foot_a.position) > 0.25 * height) {
      foot_b = p;
      break;
    }
  }
  if (!foot_b) return fail("no two leg chains reach the floor");
  // The chest: the shallowest joint of the upper body with three children, two of them long
  // (the arms). The hips: where the legs and the chest meet (above a pelvis the legs share).
  const int legs_meet = shape.common_ancestor(foot_a.joint, foot_b->joint);
  auto in_leg = [&](int j) {
    for (int c : skeleton.children(legs_meet))
      if ((shape.is_ancestor(c, foot_a.joint) || shape.is_ancestor(c, foot_b->joint)) && shape.is_ancestor(c, j)) return true;
    return false;
  };
  // How long a branch is: its bones end to end along its longest chain, whatever the pose
  // (arms folded in a guard reach no farther than the neck does).
  std::vector<double> chain_length(static_cast<std::size_t>(skeleton.size()), 0.0);
  for (int j = skeleton.size() - 1; j >= 0; --j) {
    double l = skeleton[j].end_site ? skeleton[j].end_site->norm() : 0.0;
    for (int c : skeleton.children(j)) l = std::max(l, skeleton[c].offset.norm() + chain_length[static_cast<std::size_t>(c)]);
    chain_length[static_cast<std::size_t>(j)] = l;
  }
  auto reach = [&](int child) { return skeleton[child].offset.norm() + chain_length[static_cast<std::size_t>(child)]; };
  auto depth = [&](int j) {
    int d = 0;
    for (; skeleton[j].parent >= 0; j = skeleton[j].parent) ++d;
    return d;
  };
  int chest = -1;
  std::array<int, 2> arm_roots{-1, -1};
  for (int j = 0; j < skeleton.size(); ++j) {
    if (in_leg(j) || shape.is_ancestor(j, legs_meet)) continue;
    std::vector<std::pair<double, int>> children;
    for (int c : skeleton.children(j)) children.emplace_back(reach(c), c);
    if (children.size() < 3) continue;
    std::sort(children.rbegin(), children.rend());
    if (children[1].first < 0.2 * height) continue;
    if (chest < 0 || depth(j) < depth(chest)) chest = j, arm_roots = {children[0].second, children[1].second};
  }
  if (chest < 0) return fail("no chest joint with two arms and a neck");
  const int hips_joint = shape.common_ancestor(legs_meet, chest);
  if (hips_joint < 0) return fail("the legs and the chest are in separate hierarchies");
  const std::vector<int> spine_path = shape.path_from(hips_joint, chest);
  const int chest_index = static_cast<int>(spine_path.size()) - 1;
  const int spine_joint = spine_path[static_cast<std::size_t>(chest_index / 2)];

  // Neck and head: the chest's other long child, up to its farthest point; along it the
  // joint a name calls the head, else the last one but a trailing end joint ("HeadTop_End").
  int neck_root = -1;
  double neck_reach = -1;
  for (int c : skeleton.children(chest))
    if (c != arm_roots[0] && c != arm_roots[1] && reach(c) > neck_reach) neck_root = c, neck_reach = reach(c);
  // The end of a branch: its leaf farthest along the bones (not in space, which a bent
  // elbow would decide).
  auto along_bones = [&](const Point& p, int from) {
    double l = p.end_site ? skeleton[p.joint].end_site->norm() : 0.0;
    for (int j = p.joint; j >= 0 && j != from; j = skeleton[j].parent) l += skeleton[j].offset.norm();
    return l;
  };
  auto farthest_leaf = [&](int root, int from) {
    Point far{root, false, shape.rest[static_cast<std::size_t>(root)]};
    double far_length = -1;
    for (const Point& p : leaves)
      if (shape.is_ancestor(root, p.joint) && along_bones(p, from) > far_length + 1e-12) far = p, far_length = along_bones(p, from);
    return far;
  };
  std::vector<int> neck_path = shape.path_from(chest, farthest_leaf(neck_root, chest).joint);
  auto end_like = [&](int j) { return names_any(skeleton[j].name, {"end", "top", "nub", "tip", "site"}); };
  while (neck_path.size() > 1 && end_like(neck_path.back())) neck_path.pop_back();
  if (neck_path.empty()) return fail("nothing above the shoulders for the head");
  std::size_t head_index = neck_path.size() - 1;
  for (std::size_t i = 0; i < neck_path.size(); ++i)
    if (names_any(skeleton[neck_path[i]].name, {"head"}) && !end_like(neck_path[i])) {
      head_index = i;
      break;
    }
  const int head_joint = neck_path[head_index];
  const int neck_joint = head_index > 0 ? neck_path[head_index - 1] : head_joint;

  auto chain = [&](int from, const Point& end) {
    std::vector<Point> pts{{from, false, shape.rest[static_cast<std::size_t>(from)]}};
    for (int j : shape.path_from(from, end.joint)) pts.push_back({j, false, shape.rest[static_cast<std::size_t>(j)]});
    if (end.end_site) pts.push_back(end);
    return pts;
  };
  std::optional<Limb> legs[2] = {limb_along(shape, chain(hips_joint, foot_a), {"knee", "shin", "calf", "tibia", "lowerleg"}),
                                 limb_along(shape, chain(hips_joint, *foot_b), {"knee", "shin", "calf", "tibia", "lowerleg"})};
  if (!legs[0] || !legs[1] || !legs[0]->tip || !legs[1]->tip) return fail("a leg chain has no hip, knee, ankle and toe");

  // The arm chain runs to the end of its branch (a fingertip).
  std::optional<Limb> arms[2];
  const Vec3 chest_position = shape.rest[static_cast<std::size_t>(chest)];
  for (int a = 0; a < 2; ++a) {
    arms[a] = limb_along(shape, chain(chest, farthest_leaf(arm_roots[static_cast<std::size_t>(a)], chest)),
                         {"elbow", "forearm", "radius", "lowerarm", "lowarm"});
    if (!arms[a]) return fail("an arm chain has no shoulder, elbow and wrist");
  }

  // Sides: the names of a chain vote; else the rest pose, with the toes pointing forward.
  auto tip_position = [&](const Limb& l) {
    const Point& t = *l.tip;
    return t.end_site ? pose.end_sites[static_cast<std::size_t>(t.joint)] : shape.rest[static_cast<std::size_t>(t.joint)];
  };
  Vec3 forward = Vec3::Zero();
  for (const auto& l : legs) forward += tip_position(*l) - shape.rest[static_cast<std::size_t>(l->end)];
  forward -= shape.up * forward.dot(shape.up);
  const Vec3 left = shape.up.cross(forward);
  auto chain_votes = [&](const Limb& l, int branch_point) {
    int votes = 0;
    for (int j = l.end; j >= 0 && j != branch_point; j = skeleton[j].parent) votes += name_side(skeleton[j].name);
    return votes;
  };
  // True when limbs[0] is the left one.
  auto first_is_left = [&](const Limb& a, const Limb& b, int branch_a, int branch_b, const Vec3& centre) -> std::optional<bool> {
    const int va = chain_votes(a, branch_a), vb = chain_votes(b, branch_b);
    if (va > 0 && vb < 0) return true;
    if (va < 0 && vb > 0) return false;
    if (left.norm() < 1e-6 * height) return std::nullopt;
    const double sa = (shape.rest[static_cast<std::size_t>(a.upper)] - centre).dot(left);
    const double sb = (shape.rest[static_cast<std::size_t>(b.upper)] - centre).dot(left);
    if (std::abs(sa - sb) < 1e-6 * height) return std::nullopt;
    return sa > sb;
  };
  const Vec3 hips_position = shape.rest[static_cast<std::size_t>(hips_joint)];
  const auto legs_left = first_is_left(*legs[0], *legs[1], hips_joint, hips_joint, hips_position);
  const auto arms_left = first_is_left(*arms[0], *arms[1], chest, chest, chest_position);
  if (!legs_left || !arms_left) return fail("neither the names nor the rest pose tell left from right");
  const Limb& left_leg_limb = *legs[*legs_left ? 0 : 1];
  const Limb& right_leg_limb = *legs[*legs_left ? 1 : 0];
  const Limb& left_arm_limb = *arms[*arms_left ? 0 : 1];
  const Limb& right_arm_limb = *arms[*arms_left ? 1 : 0];

  std::array<std::string, joint_count> source;
  auto joint_name = [&](int j) { return skeleton[j].name; };
  source[hips] = joint_name(hips_joint);
  source[left_up_leg] = joint_name(left_leg_limb.upper), source[left_leg] = joint_name(left_leg_limb.lower);
  source[left_foot] = joint_name(left_leg_limb.end), source[left_toe] = source_name(skeleton, *left_leg_limb.tip);
  source[right_up_leg] = joint_name(right_leg_limb.upper), source[right_leg] = joint_name(right_leg_limb.lower);
  source[right_foot] = joint_name(right_leg_limb.end), source[right_toe] = source_name(skeleton, *right_leg_limb.tip);
  source[spine] = joint_name(spine_joint), source[spine1] = joint_name(chest);
  source[neck1] = joint_name(neck_joint), source[head] = joint_name(head_joint);
  source[left_arm] = joint_name(left_arm_limb.upper), source[left_fore_arm] = joint_name(left_arm_limb.lower);
  source[left_hand] = joint_name(left_arm_limb.end);
  source[right_arm] = joint_name(right_arm_limb.upper), source[right_fore_arm] = joint_name(right_arm_limb.lower);
  source[right_hand] = joint_name(right_arm_limb.end);
  JointMap map;
  for (int r = 0; r < joint_count; ++r) map.emplace_back(names[static_cast<std::size_t>(r)], source[static_cast<std::size_t>(r)]);
  return map;
}

}  // namespace

std::optional<JointMap> match_feature_rig(const Clip& clip, std::string* why_not) {
  // Some rigs keep their rest pose in rotations, their offsets all along one axis (Bandai
  // Namco's): then the motion shows the shape, in a frame where the feet are lowest (not a
  // kick, not a crouch with the hands by the feet).
  std::string why_rest;
  if (auto map = match_in_pose(clip.skeleton, pose_of(clip, -1), clip.metadata.up, &why_rest)) return map;
  const int frames = clip.motion.frame_count();
  std::string why_frames;
  for (int k = 0; k < std::min(frames, 8); ++k) {
    const int frame = static_cast<int>(static_cast<long long>(frames - 1) * k / std::max(1, std::min(frames, 8) - 1));
    if (auto map = match_in_pose(clip.skeleton, pose_of(clip, frame), clip.metadata.up, k == 0 ? &why_frames : nullptr)) return map;
  }
  if (why_not) *why_not = frames > 0 ? "in the rest pose " + why_rest + "; in the motion " + why_frames : why_rest;
  return std::nullopt;
}

std::string joint_map_text(const JointMap& map) {
  std::size_t width = 0;
  for (const auto& [target, source] : map) width = std::max(width, target.size());
  std::string text;
  for (const auto& [target, source] : map) text += target + std::string(width + 1 - target.size(), ' ') + source + "\n";
  return text;
}

}  // namespace mtk
