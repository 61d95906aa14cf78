#include <mtk/ops/smpl_rig.hpp>

#include <cctype>

namespace mtk::smpl {
namespace {

// SMPL's kinematic tree (its kintree_table), joint names as the SMPL papers give them.
const std::vector<std::string> body = {"pelvis",     "left_hip",    "right_hip",    "spine1",      "left_knee",     "right_knee",
                                       "spine2",     "left_ankle",  "right_ankle",  "spine3",      "left_foot",     "right_foot",
                                       "neck",       "left_collar", "right_collar", "head",        "left_shoulder", "right_shoulder",
                                       "left_elbow", "right_elbow", "left_wrist",   "right_wrist", "left_hand",     "right_hand"};
const std::vector<int> body_parents = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21};

}  // namespace

std::vector<std::string> joint_names(std::size_t count) {
  if (count == 22 || count == 24) return {body.begin(), body.begin() + static_cast<std::ptrdiff_t>(count)};
  if (count != 52 && count != 55) return {};
  std::vector<std::string> names(body.begin(), body.begin() + 22);
  if (count == 55) names.insert(names.end(), {"jaw", "left_eye_smplhf", "right_eye_smplhf"});
  for (const char* side : {"left", "right"})
    for (const char* finger : {"index", "middle", "pinky", "ring", "thumb"})
      for (int k = 1; k <= 3; ++k) names.push_back(std::string(side) + "_" + finger + std::to_string(k));
  return names;
}

std::vector<int> parents(std::size_t count) {
  if (count == 22 || count == 24) return {body_parents.begin(), body_parents.begin() + static_cast<std::ptrdiff_t>(count)};
  if (count != 52 && count != 55) return {};
  std::vector<int> out(body_parents.begin(), body_parents.begin() + 22);
  if (count == 55) out.insert(out.end(), {15, 15, 15});  // jaw and eyes hang from the head
  for (int wrist : {20, 21})
    for (int finger = 0; finger < 5; ++finger)
      for (int k = 0; k < 3; ++k) out.push_back(k == 0 ? wrist : static_cast<int>(out.size()) - 1);
  return out;
}

std::string canonical_name(const std::string& text) {
  std::string name = text;
  for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const char* prefix : {"m_avg_", "f_avg_"})
    if (name.rfind(prefix, 0) == 0) name = name.substr(6);
  if (name.rfind("l_", 0) == 0) name = "left_" + name.substr(2);
  if (name.rfind("r_", 0) == 0) name = "right_" + name.substr(2);
  return name;
}

}  // namespace mtk::smpl
