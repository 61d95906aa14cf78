#pragma once
// A Model's transform as the FBX SDK defines it, every term included:
//   Local = T * Roff * Rp * Rpre * R * Rpost^-1 * Rp^-1 * Soff * Sp * S * Sp^-1
// (Rpre and Rpost always in XYZ order, R in the model's RotationOrder; without
// RotationActive, R alone in XYZ), and the world transform under each InheritType.
// Geometric terms move only the model's own geometry, never its children, so a joint's
// place does not depend on them.

#include "fbx_scene.hpp"

#include <mtk/math.hpp>

#include <Eigen/Geometry>

namespace mtk::fbx {

struct TransformTerms {
  Vec3 translation = Vec3::Zero(), rotation = Vec3::Zero(), scaling = Vec3::Ones();  // degrees for rotations
  Vec3 pre_rotation = Vec3::Zero(), post_rotation = Vec3::Zero();
  Vec3 rotation_offset = Vec3::Zero(), rotation_pivot = Vec3::Zero(), scaling_offset = Vec3::Zero(), scaling_pivot = Vec3::Zero();
  int rotation_order = 0;  // 0 XYZ, 1 XZY, 2 YZX, 3 YXZ, 4 ZXY, 5 ZYX (named by the axis applied first); 6 spheric: XYZ
  bool rotation_active = false;
  int inherit_type = 1;  // 0 RrSs (scale componentwise), 1 RSrs (plain product), 2 Rrs (parent's scale ignored)
};

// The terms of a model's properties (its template's defaults under them).
TransformTerms transform_terms(const PropertyTable& properties);

// The rotation of Euler angles in degrees, `order` as RotationOrder names it.
Quat euler_rotation(const Vec3& degrees, int order);

struct LocalTransform {
  Quat rotation = Quat::Identity();  // Rpre * R * Rpost^-1
  Vec3 translation = Vec3::Zero();   // where the product above puts the origin
  Vec3 scaling = Vec3::Ones();       // S
};
LocalTransform local_transform(const TransformTerms& terms);

// What of a local transform stays when only T, R and S change: the rotation order and the
// pre and post rotations, worked out once per model.
struct RotationSpace {
  int order = 0;
  bool framed = false;  // pre or post rotation other than none
  Quat pre = Quat::Identity(), post_inverse = Quat::Identity();
};
RotationSpace rotation_space(const TransformTerms& terms);
LocalTransform local_transform(const TransformTerms& terms, const RotationSpace& space);

struct WorldTransform {
  Quat rotation = Quat::Identity();  // the rotation part (scale and shear taken out)
  Vec3 position = Vec3::Zero();
  Vec3 scale = Vec3::Ones();       // componentwise world scale, as RrSs children inherit it
  Mat3 linear = Mat3::Identity();  // the whole linear part; kept only when not similar
  // The linear part is the rotation times one positive scale (`uniform`): no scale, or the
  // same on every axis, here and above. Such transforms compose without a decomposition.
  bool similar = true;
  double uniform = 1;
};
// A linear map's polar factor, the rotation nearest it (a mirroring scale keeps a
// rotation, the mirror goes to the scale), and its singular values.
struct PolarFactor {
  Mat3 rotation;
  Vec3 singular_values;
};
PolarFactor polar_factor(const Mat3& linear);

// `parent`, and the parent's local scaling (what Rrs takes back out).
WorldTransform world_transform(const WorldTransform& parent, const Vec3& parent_scaling, const LocalTransform& local, int inherit_type);

}  // namespace mtk::fbx
