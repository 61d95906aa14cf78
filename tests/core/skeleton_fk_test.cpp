#include <mtk/fk.hpp>

#include <gtest/gtest.h>

namespace mtk {
namespace {

// root -> a (offset 1 along x) -> b (offset 1 along x), b ends 1 further.
Clip chain(int frames) {
  Clip clip;
  Joint root{"root", -1, Vec3::Zero(), {Channel::tx, Channel::ty, Channel::tz, Channel::rz}};
  Joint a{"a", 0, Vec3(1, 0, 0), {Channel::rz}};
  Joint b{"b", 1, Vec3(1, 0, 0), {Channel::rz}};
  b.end_site = Vec3(1, 0, 0);
  clip.skeleton.joints = {root, a, b};
  clip.motion = Motion(frames, 3, 30.0, {0});
  return clip;
}

TEST(Fk, RestPoseIsOffsetsAddedUp) {
  Clip clip = chain(1);
  auto p = world_positions(clip);
  EXPECT_TRUE(p[0].isApprox(Vec3(0, 0, 0)));
  EXPECT_TRUE(p[1].isApprox(Vec3(1, 0, 0)));
  EXPECT_TRUE(p[2].isApprox(Vec3(2, 0, 0)));
}

TEST(Fk, ParentRotationCarriesChildren) {
  Clip clip = chain(2);
  clip.motion.translation(1, 0) = Vec3(0, 5, 0);
  clip.motion.rotation(1, 1) = axis_rotation(Axis::z, std::numbers::pi / 2);  // a turns 90 degrees
  auto p = world_positions(clip);
  const Vec3* f1 = &p[3];
  EXPECT_TRUE(f1[0].isApprox(Vec3(0, 5, 0)));
  EXPECT_TRUE(f1[1].isApprox(Vec3(1, 5, 0)));
  EXPECT_LT((f1[2] - Vec3(1, 6, 0)).norm(), 1e-12);  // b swung up around a
  auto tips = world_end_sites(clip.skeleton, clip.motion, 1, 2);
  ASSERT_EQ(tips.size(), 1u);
  EXPECT_LT((tips[0] - Vec3(1, 7, 0)).norm(), 1e-12);
}

TEST(Fk, RestHeightUsesTheUpAxis) {
  Clip clip = chain(1);
  // Along x the chain is 3 long; it has no height along y, so the diagonal is used.
  EXPECT_NEAR(rest_height(clip.skeleton, UpAxis::y), 3.0, 1e-12);
  clip.skeleton[1].offset = Vec3(0, 1, 0);
  clip.skeleton[2].offset = Vec3(0, 1, 0);
  clip.skeleton[2].end_site = Vec3(0, 0.5, 0);
  EXPECT_NEAR(rest_height(clip.skeleton, UpAxis::y), 2.5, 1e-12);
}

TEST(Fk, WorldErrorFindsTheWorstJoint) {
  Clip a = chain(3), b = chain(3);
  b.motion.rotation(2, 1) = axis_rotation(Axis::z, 0.1);
  WorldError e = world_position_error(a, b);
  EXPECT_EQ(e.frame, 2);
  EXPECT_EQ(e.joint, "b");
  EXPECT_NEAR(e.max, 2 * std::sin(0.05), 1e-12);
  EXPECT_EQ(e.compared_joints, 3);
}

TEST(Skeleton, ChannelValuesInvertChannelRotationWithAFrame) {
  // An Acclaim bone: dofs rx rz about an axis frame C rotated 20 degrees about z.
  Joint j{"bone",
          0,
          Vec3::Zero(),
          {Channel::rx, Channel::rz},
          RotationComposition::first_innermost,
          axis_rotation(Axis::z, degrees_to_radians(20))};
  double in[] = {0.3, -0.7};
  Quat local = channel_rotation(j, in);
  // M = Rz * Rx (rx applied first), seen through C.
  Quat expected = j.channel_frame * (axis_rotation(Axis::z, -0.7) * axis_rotation(Axis::x, 0.3)) * j.channel_frame.conjugate();
  EXPECT_LT(rotation_distance(local, expected), 1e-14);
  double out[2];
  EXPECT_LT(channel_values(j, local, out), 1e-12);
  EXPECT_NEAR(out[0], 0.3, 1e-12);
  EXPECT_NEAR(out[1], -0.7, 1e-12);
}

TEST(Skeleton, ProblemsNameTheJoint) {
  Skeleton s;
  s.joints = {Joint{"root", -1}, Joint{"arm", 2}, Joint{"arm", 0}};
  auto p = s.problems();
  ASSERT_GE(p.size(), 2u);
  EXPECT_NE(p[0].find("'arm': parent index must come before the joint"), std::string::npos);
  EXPECT_NE(p[1].find("duplicate joint name"), std::string::npos);
}

}  // namespace
}  // namespace mtk
