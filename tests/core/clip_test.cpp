#include <mtk/clip.hpp>
#include <mtk/detail/clip_bytes.hpp>
#include <mtk/error.hpp>

#include "test_support.hpp"

#include <cmath>
#include <cstring>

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

TEST(ClipBytes, AClipComesBackBitForBitAndBrokenBytesAreRefused) {
  // What a child process that read a file through Assimp hands its parent.
  Clip clip = test::import_path(test::sample("07_01.amc"));
  clip.contacts.joints = {"lfoot"};
  clip.contacts.flags.assign(static_cast<std::size_t>(clip.motion.frame_count()), 1);
  clip.metadata.properties.push_back({"key", std::string("value\0with nul", 15)});
  const std::string bytes = encode_clip(clip);
  const Clip back = decode_clip(bytes, "child");
  EXPECT_EQ(encode_clip(back), bytes);
  EXPECT_EQ(back.skeleton.size(), clip.skeleton.size());
  EXPECT_EQ(std::memcmp(back.motion.rotations().data(), clip.motion.rotations().data(), clip.motion.rotations().size() * sizeof(Quat)), 0);
  EXPECT_EQ(back.metadata.properties.back().second.size(), 15u);
  // Cut anywhere, or with a byte more, it is refused.
  for (std::size_t cut : {std::size_t{0}, std::size_t{7}, std::size_t{100}, bytes.size() / 2, bytes.size() - 1}) {
    Error e = test::error_of([&] { decode_clip(std::string_view(bytes).substr(0, cut), "child"); });
    EXPECT_EQ(e.code(), ErrorCode::bad_input) << cut;
  }
  EXPECT_NE(test::error_of([&] { decode_clip(bytes + "x", "child"); }).message().find("bytes after its end"), std::string::npos);
  // A count the bytes cannot hold is refused before anything is allocated for it.
  std::string huge = bytes;
  const std::uint32_t joints = 0x7fffffff;
  std::memcpy(huge.data() + 8, &joints, 4);
  EXPECT_NE(test::error_of([&] { decode_clip(huge, "child"); }).message().find("more than the bytes left hold"), std::string::npos);
}

}  // namespace
}  // namespace mtk
