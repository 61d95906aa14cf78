#include "assimp_check.hpp"

#include <mtk/fk.hpp>

#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include <limits>
#include <map>
#include <type_traits>

namespace mtk::test {

namespace {

Eigen::Matrix4d to_eigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d out;
  out << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4;
  return out;
}

struct Walker {
  std::map<std::string, const aiNodeAnim*> channels;
  std::map<std::string, Eigen::Vector3d> world;
  unsigned key = 0;

  void visit(const aiNode* node, const Eigen::Matrix4d& parent) {
    Eigen::Matrix4d local = to_eigen(node->mTransformation);
    auto it = channels.find(node->mName.C_Str());
    if (it != channels.end()) {
      const aiNodeAnim* a = it->second;
      Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
      if (a->mNumRotationKeys) {
        const aiQuaternion& q = a->mRotationKeys[std::min(key, a->mNumRotationKeys - 1)].mValue;
        m.block<3, 3>(0, 0) = Eigen::Quaterniond(q.w, q.x, q.y, q.z).toRotationMatrix();
      } else {
        m.block<3, 3>(0, 0) = local.block<3, 3>(0, 0);
      }
      if (a->mNumPositionKeys) {
        const aiVector3D& p = a->mPositionKeys[std::min(key, a->mNumPositionKeys - 1)].mValue;
        m.block<3, 1>(0, 3) = Eigen::Vector3d(p.x, p.y, p.z);
      } else {
        m.block<3, 1>(0, 3) = local.block<3, 1>(0, 3);
      }
      local = m;
    }
    Eigen::Matrix4d global = parent * local;
    world[node->mName.C_Str()] = global.block<3, 1>(0, 3);
    for (unsigned c = 0; c < node->mNumChildren; ++c) visit(node->mChildren[c], global);
  }
};

// Reads the file; on failure (or without animation) says why in `out` and returns null.
const aiScene* read_animated(Assimp::Importer& importer, const std::filesystem::path& file, AssimpComparison& out) {
  const aiScene* scene = importer.ReadFile(file.string(), 0);
  if (!scene) {
    out.error = importer.GetErrorString();
    return nullptr;
  }
  out.read = true;
  if (scene->mNumAnimations == 0) {
    out.error = "no animation";
    return nullptr;
  }
  return scene;
}

// Compares Assimp's world positions of one frame with mtk's FK, joint by joint by name.
void compare_pose(const std::map<std::string, Eigen::Vector3d>& world, const Clip& clip, int f, AssimpComparison& out) {
  std::vector<Quat> rotations(static_cast<std::size_t>(clip.skeleton.size()));
  std::vector<Vec3> positions(rotations.size());
  world_pose(clip.skeleton, clip.motion, f, rotations, positions);
  int compared = 0;
  for (int j = 0; j < clip.skeleton.size(); ++j) {
    auto it = world.find(clip.skeleton[j].name);
    if (it == world.end()) continue;
    ++compared;
    const double d = (it->second - positions[static_cast<std::size_t>(j)]).norm();
    if (d > out.max_error) {
      out.max_error = d;
      out.worst = clip.skeleton[j].name + " @ frame " + std::to_string(f);
    }
  }
  out.joints_compared = compared;
}

template <class Key>
auto sample_keys(const Key* keys, unsigned count, double time) {
  using Value = decltype(keys[0].mValue);
  if (time <= keys[0].mTime) return keys[0].mValue;
  for (unsigned k = 0; k + 1 < count; ++k) {
    if (time > keys[k + 1].mTime) continue;
    const double t = (time - keys[k].mTime) / (keys[k + 1].mTime - keys[k].mTime);
    Value out;
    if constexpr (std::is_same_v<Value, aiQuaternion>) {
      aiQuaternion::Interpolate(out, keys[k].mValue, keys[k + 1].mValue, static_cast<ai_real>(t));
    } else {
      out = keys[k].mValue + (keys[k + 1].mValue - keys[k].mValue) * static_cast<ai_real>(t);
    }
    return out;
  }
  return keys[count - 1].mValue;
}

void world_at(const aiNode* node, const Eigen::Matrix4d& parent, double ticks, const std::map<std::string, const aiNodeAnim*>& channels,
              std::map<std::string, Eigen::Vector3d>& world) {
  Eigen::Matrix4d local = to_eigen(node->mTransformation);
  auto it = channels.find(node->mName.C_Str());
  if (it != channels.end()) {
    const aiNodeAnim* a = it->second;
    aiVector3D scale, position;
    aiQuaternion rotation;
    node->mTransformation.Decompose(scale, rotation, position);
    if (a->mNumPositionKeys) position = sample_keys(a->mPositionKeys, a->mNumPositionKeys, ticks);
    if (a->mNumRotationKeys) rotation = sample_keys(a->mRotationKeys, a->mNumRotationKeys, ticks);
    if (a->mNumScalingKeys) scale = sample_keys(a->mScalingKeys, a->mNumScalingKeys, ticks);
    local = to_eigen(aiMatrix4x4(scale, rotation.Normalize(), position));
  }
  const Eigen::Matrix4d global = parent * local;
  world[node->mName.C_Str()] = global.block<3, 1>(0, 3);
  for (unsigned c = 0; c < node->mNumChildren; ++c) world_at(node->mChildren[c], global, ticks, channels, world);
}

}  // namespace

AssimpComparison compare_with_assimp(const std::filesystem::path& file, const Clip& clip, int frame_step) {
  AssimpComparison out;
  Assimp::Importer importer;
  const aiScene* scene = read_animated(importer, file, out);
  if (!scene) return out;
  Walker walker;
  const aiAnimation* anim = scene->mAnimations[0];
  for (unsigned c = 0; c < anim->mNumChannels; ++c) {
    walker.channels[anim->mChannels[c]->mNodeName.C_Str()] = anim->mChannels[c];
    out.frames = std::max<int>(out.frames, static_cast<int>(anim->mChannels[c]->mNumRotationKeys));
  }
  for (int f = 0; f < clip.motion.frame_count(); f += std::max(1, frame_step)) {
    walker.key = static_cast<unsigned>(f);
    walker.world.clear();
    walker.visit(scene->mRootNode, Eigen::Matrix4d::Identity());
    compare_pose(walker.world, clip, f, out);
  }
  return out;
}

AssimpComparison compare_with_assimp_at_frame_times(const std::filesystem::path& file, const Clip& clip, int frame_step) {
  AssimpComparison out;
  Assimp::Importer importer;
  const aiScene* scene = read_animated(importer, file, out);
  if (!scene) return out;
  const aiAnimation* anim = scene->mAnimations[0];
  std::map<std::string, const aiNodeAnim*> channels;
  double first = std::numeric_limits<double>::infinity();
  for (unsigned c = 0; c < anim->mNumChannels; ++c) {
    const aiNodeAnim* a = anim->mChannels[c];
    channels[a->mNodeName.C_Str()] = a;
    if (a->mNumPositionKeys) first = std::min(first, a->mPositionKeys[0].mTime);
    if (a->mNumRotationKeys) first = std::min(first, a->mRotationKeys[0].mTime);
    if (a->mNumScalingKeys) first = std::min(first, a->mScalingKeys[0].mTime);
  }
  const double tps = anim->mTicksPerSecond > 0 ? anim->mTicksPerSecond : 25.0;
  std::map<std::string, Eigen::Vector3d> world;
  for (int f = 0; f < clip.motion.frame_count(); f += std::max(1, frame_step)) {
    world.clear();
    world_at(scene->mRootNode, Eigen::Matrix4d::Identity(), first + f * tps / clip.motion.frame_rate, channels, world);
    compare_pose(world, clip, f, out);
  }
  out.frames = clip.motion.frame_count();
  return out;
}

}  // namespace mtk::test
