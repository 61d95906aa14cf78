#include "fbx_transform.hpp"

#include <Eigen/SVD>

#include <cmath>
#include <numbers>

namespace mtk::fbx {

TransformTerms transform_terms(const PropertyTable& p) {
  TransformTerms t;
  t.translation = p.vec3("Lcl Translation", t.translation);
  t.rotation = p.vec3("Lcl Rotation", t.rotation);
  t.scaling = p.vec3("Lcl Scaling", t.scaling);
  t.pre_rotation = p.vec3("PreRotation", t.pre_rotation);
  t.post_rotation = p.vec3("PostRotation", t.post_rotation);
  t.rotation_offset = p.vec3("RotationOffset", t.rotation_offset);
  t.rotation_pivot = p.vec3("RotationPivot", t.rotation_pivot);
  t.scaling_offset = p.vec3("ScalingOffset", t.scaling_offset);
  t.scaling_pivot = p.vec3("ScalingPivot", t.scaling_pivot);
  const double order = p.number("RotationOrder", 0);
  t.rotation_order = order >= 0 && order <= 6 && order == std::floor(order) ? static_cast<int>(order) : 0;
  // Off in the SDK's Model template, which most files carry; on when nothing says.
  t.rotation_active = p.number("RotationActive", 1) != 0 && p.number("RotationSpaceForLimitOnly", 0) == 0;
  const double inherit = p.number("InheritType", 1);
  t.inherit_type = inherit == 0 || inherit == 2 ? static_cast<int>(inherit) : 1;
  return t;
}

Quat euler_rotation(const Vec3& degrees, int order) {
  const double half = std::numbers::pi / 360;
  const auto about = [&](double angle, int axis) {
    if (angle == 0) return Quat::Identity();
    double s, c;
    ::sincos(angle * half, &s, &c);
    return Quat(c, axis == 0 ? s : 0, axis == 1 ? s : 0, axis == 2 ? s : 0);
  };
  const Quat x = about(degrees.x(), 0), y = about(degrees.y(), 1), z = about(degrees.z(), 2);
  switch (order) {  // the first named axis is applied first: it stands rightmost
    case 1:
      return y * z * x;  // XZY
    case 2:
      return x * z * y;  // YZX
    case 3:
      return z * x * y;  // YXZ
    case 4:
      return y * x * z;  // ZXY
    case 5:
      return x * y * z;  // ZYX
    default:
      return z * y * x;  // XYZ, and spheric XYZ
  }
}

RotationSpace rotation_space(const TransformTerms& t) {
  RotationSpace space;
  if (!t.rotation_active) return space;  // R alone, in XYZ
  space.order = t.rotation_order;
  space.framed = t.pre_rotation != Vec3::Zero() || t.post_rotation != Vec3::Zero();
  space.pre = euler_rotation(t.pre_rotation, 0);
  space.post_inverse = euler_rotation(t.post_rotation, 0).conjugate();
  return space;
}

LocalTransform local_transform(const TransformTerms& t) { return local_transform(t, rotation_space(t)); }

LocalTransform local_transform(const TransformTerms& t, const RotationSpace& space) {
  LocalTransform out;
  const Quat r = euler_rotation(t.rotation, space.order);
  out.rotation = space.framed ? Quat(space.pre * r * space.post_inverse) : r;
  out.scaling = t.scaling;
  // T * Roff * Rp * R * Rp^-1 * Soff * Sp * S * Sp^-1 applied to the origin.
  // T itself when there is no offset or pivot to add (the common joint).
  out.translation = t.rotation_offset == Vec3::Zero() && t.rotation_pivot == Vec3::Zero()
                        ? t.translation
                        : Vec3(t.translation + t.rotation_offset + t.rotation_pivot);
  const Vec3 inner = -t.rotation_pivot + t.scaling_offset + t.scaling_pivot - t.scaling.cwiseProduct(t.scaling_pivot);
  if (inner != Vec3::Zero()) out.translation += out.rotation * inner;
  return out;
}

PolarFactor polar_factor(const Mat3& linear) {
  Eigen::JacobiSVD<Mat3> svd(linear, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 r = svd.matrixU() * svd.matrixV().transpose();
  if (r.determinant() < 0) {  // a mirroring scale: keep a rotation, the mirror goes to the scale
    Mat3 u = svd.matrixU();
    u.col(2) = -u.col(2);
    r = u * svd.matrixV().transpose();
  }
  return {r, svd.singularValues()};
}

WorldTransform world_transform(const WorldTransform& parent, const Vec3& parent_scaling, const LocalTransform& local, int inherit_type) {
  WorldTransform w;
  // Uniform to a millionth: baked scales carry float noise (0.99999994), which no joint's
  // place can show.
  const auto uniform_scale = [](const Vec3& v) {
    return v.x() > 0 && std::abs(v.y() - v.x()) <= 1e-6 * v.x() && std::abs(v.z() - v.x()) <= 1e-6 * v.x();
  };
  const double s = local.scaling.x();
  const bool uniform = uniform_scale(local.scaling), parent_uniform = uniform_scale(parent_scaling);
  if (parent.similar && uniform && (inherit_type != 2 || parent_uniform)) {  // the common case: no shear to take apart
    w.rotation = parent.rotation * local.rotation;
    w.position = parent.position + parent.uniform * (parent.rotation * local.translation);
    w.uniform = (inherit_type == 2 ? parent.uniform / parent_scaling.x() : parent.uniform) * s;
    w.scale = Vec3::Constant(w.uniform);
    return w;
  }
  w.similar = false;
  const Mat3 parent_linear = parent.similar ? Mat3(parent.rotation.toRotationMatrix() * parent.uniform) : parent.linear;
  w.position = parent.position + parent_linear * local.translation;
  if (inherit_type == 0) {  // RrSs: rotations compose, scales multiply per axis
    w.rotation = (parent.rotation * local.rotation).normalized();
    w.scale = parent.scale.cwiseProduct(local.scaling);
    w.linear = w.rotation.toRotationMatrix() * w.scale.asDiagonal();
  } else {
    Mat3 linear = parent_linear;
    if (inherit_type == 2) {  // Rrs: the parent's own scaling is taken back out
      Vec3 inverse = Vec3::Ones();
      for (int k = 0; k < 3; ++k) inverse[k] = parent_scaling[k] != 0 ? 1 / parent_scaling[k] : 0;
      linear = linear * inverse.asDiagonal();
    }
    w.linear = linear * local.rotation.toRotationMatrix() * local.scaling.asDiagonal();
    const bool plain = (w.linear.transpose() * w.linear - Mat3::Identity()).cwiseAbs().maxCoeff() < 1e-12;
    w.rotation = plain ? Quat(w.linear).normalized() : Quat(polar_factor(w.linear).rotation).normalized();
    for (int k = 0; k < 3; ++k) w.scale[k] = w.linear.col(k).norm();
  }
  return w;
}

}  // namespace mtk::fbx
