#include <mtk/clip.hpp>
#include <mtk/error.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace mtk {
namespace {

Clip two_joints() {
  Clip clip;
  clip.skeleton.joints = {Joint{"root", -1}, Joint{"leg", 0, Vec3(0, -1, 0)}};
  clip.motion = Motion(4, 2, 120.0, {0});
  return clip;
}

bool has_problem(const Clip& clip, const std::string& text) {
  for (const auto& p : problems(clip))
    if (p.find(text) != std::string::npos) return true;
  return false;
}

TEST(ClipValidation, AValidClipHasNoProblems) { EXPECT_TRUE(problems(two_joints()).empty()); }

TEST(ClipValidation, NanRotationIsNamedByFrameAndJoint) {
  Clip clip = two_joints();
  clip.motion.rotation(2, 1).w() = std::nan("");
  EXPECT_TRUE(has_problem(clip, "frame 2, joint 'leg': rotation is not a finite unit quaternion"));
}

TEST(ClipValidation, NonUnitQuaternion) {
  Clip clip = two_joints();
  clip.motion.rotation(0, 0) = Quat(2, 0, 0, 0);
  EXPECT_TRUE(has_problem(clip, "not a finite unit quaternion"));
}

TEST(ClipValidation, InfiniteTranslation) {
  Clip clip = two_joints();
  clip.motion.translation(3, 0).x() = INFINITY;
  EXPECT_TRUE(has_problem(clip, "frame 3, joint 'root': translation is not finite"));
}

TEST(ClipValidation, FrameRateMustBePositive) {
  Clip clip = two_joints();
  clip.motion.frame_rate = 0;
  EXPECT_TRUE(has_problem(clip, "frame rate must be positive"));
}

TEST(ClipValidation, MotionAndSkeletonSizesMustAgree) {
  Clip clip = two_joints();
  clip.motion = Motion(4, 3, 120.0, {});
  EXPECT_TRUE(has_problem(clip, "motion has 3 joints, skeleton 2"));
}

TEST(ClipValidation, ValidateThrowsBadInputNamingTheFile) {
  Clip clip = two_joints();
  clip.metadata.metres_per_unit = -1;
  try {
    validate(clip, "walk.bvh");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::bad_input);
    EXPECT_EQ(std::string(e.what()), "walk.bvh: invalid clip: length unit must be positive and finite");
  }
}

TEST(Motion, SliceKeepsFramesAndTracks) {
  Clip clip = two_joints();
  clip.motion.translation(2, 0) = Vec3(1, 2, 3);
  clip.motion.rotation(3, 1) = Quat(0, 1, 0, 0);
  Motion part = clip.motion.slice(2, 4);
  EXPECT_EQ(part.frame_count(), 2);
  EXPECT_TRUE(part.translation(0, 0).isApprox(Vec3(1, 2, 3)));
  EXPECT_TRUE(part.rotation(1, 1).coeffs().isApprox(Quat(0, 1, 0, 0).coeffs()));
  EXPECT_EQ(part.track_of(0), 0);
  EXPECT_EQ(part.track_of(1), -1);
}

}  // namespace
}  // namespace mtk
