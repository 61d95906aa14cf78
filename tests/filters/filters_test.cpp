#include <mtk/clip_ops.hpp>
#include <mtk/fk.hpp>
#include <mtk/io.hpp>
#include <mtk/ops/frame_of_reference.hpp>
#include <mtk/ops/key_reduction.hpp>
#include <mtk/ops/retarget.hpp>
#include <mtk/ops/root_motion.hpp>
#include <mtk/signal.hpp>

#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <sstream>
#include <tuple>

namespace mtk {
namespace {

using test::error_of;
namespace fs = std::filesystem;

Clip apply(Clip clip, const std::string& filter, const OptionValues& options = {}) {
  CollectedDiagnostics d;
  return test::registry().apply(test::registry().filter(filter), std::move(clip), options, d);
}

const Clip& cmu_jumps() {
  static const Clip clip = test::import_path(test::sample("01_01.amc"));
  return clip;
}
const Clip& cmu_walk() {
  static const Clip clip = test::import_path(test::sample("07_01.amc"));
  return clip;
}
const Clip& daz_run() {
  static const Clip clip = test::import_path(test::sample("09_06.bvh"));
  return clip;
}

// Mean |d^3 p / dt^3| of world joint positions, in metres per second cubed.
double jerk(const Clip& clip) {
  auto p = world_positions(clip);
  const auto j = static_cast<std::size_t>(clip.skeleton.size());
  const double rate = clip.motion.frame_rate;
  double sum = 0;
  long n = 0;
  for (std::size_t f = 3; f < p.size() / j; ++f)
    for (std::size_t k = 0; k < j; ++k) {
      Vec3 d3 = p[f * j + k] - 3 * p[(f - 1) * j + k] + 3 * p[(f - 2) * j + k] - p[(f - 3) * j + k];
      sum += d3.norm() * rate * rate * rate;
      ++n;
    }
  return sum / static_cast<double>(n) * clip.metadata.metres_per_unit;
}

// A one-joint clip whose root x follows `signal(t)`.
Clip signal_clip(double rate, int frames, const std::function<double(double)>& signal) {
  Clip clip;
  clip.skeleton.joints = {Joint{"root", -1, Vec3::Zero(), {Channel::tx, Channel::ty, Channel::tz}}};
  clip.motion = Motion(frames, 1, rate, {0});
  for (int f = 0; f < frames; ++f) clip.motion.translation(f, 0) = Vec3(signal(f / rate), 0, 0);
  return clip;
}

double amplitude_in_middle(const Clip& clip) {
  double peak = 0;
  const int n = clip.motion.frame_count();
  for (int f = n / 4; f < 3 * n / 4; ++f) peak = std::max(peak, std::abs(clip.motion.translation(f, 0).x()));
  return peak;
}

TEST(Resample, CmuQuarterRateKeepsEveryFourthFrameExactly) {
  Clip out = apply(cmu_jumps(), "resample", {{"fps", "30"}});
  const Motion& in = cmu_jumps().motion;
  EXPECT_DOUBLE_EQ(out.motion.frame_rate, 30.0);
  ASSERT_EQ(out.motion.frame_count(), (in.frame_count() - 1) / 4 + 1);
  for (int k = 0; k < out.motion.frame_count(); ++k) {
    for (int j = 0; j < in.joint_count(); ++j) ASSERT_EQ(out.motion.rotation(k, j).coeffs(), in.rotation(4 * k, j).coeffs());
    ASSERT_EQ(out.motion.translation(k, 0), in.translation(4 * k, 0));
  }
}

TEST(Resample, NonIntegerRatioInterpolatesBetweenNeighbours) {
  Clip walk = cmu_walk();
  Clip out = apply(walk, "resample", {{"fps", "50"}});  // 120 -> 50: ratio 2.4
  EXPECT_EQ(out.motion.frame_count(), static_cast<int>(std::floor((walk.motion.frame_count() - 1) * 50.0 / 120.0 + 1e-9)) + 1);
  // Output frame 1 sits at input 2.4: slerp 40 % of the way from frame 2 to 3.
  for (int j = 0; j < walk.skeleton.size(); ++j) {
    Quat expected = walk.motion.rotation(2, j).slerp(0.4, walk.motion.rotation(3, j));
    EXPECT_LT(rotation_distance(out.motion.rotation(1, j), expected), 1e-12);
  }
  Vec3 t = 0.6 * walk.motion.translation(2, 0) + 0.4 * walk.motion.translation(3, 0);
  EXPECT_LT((out.motion.translation(1, 0) - t).norm(), 1e-12);
  // Upsampling then coming back lands on the original frames.
  Clip up = apply(walk, "resample", {{"fps", "240"}});
  Clip back = apply(up, "resample", {{"fps", "120"}});
  EXPECT_LT(world_position_error(walk, back).max, 1e-12);
}

TEST(Lowpass, ButterworthAttenuatesTenHertzAndPassesOneHertzAtThirtyFps) {
  const double rate = 30, cutoff = 6;
  auto sine = [](double hz) { return [hz](double t) { return std::sin(2 * std::numbers::pi * hz * t); }; };
  // Amplitudes against the unfiltered signal sampled the same way (a 10 Hz sine sampled at
  // 30 fps peaks at sin(120 degrees), not 1).
  Clip ten_in = signal_clip(rate, 600, sine(10));
  Clip ten = apply(ten_in, "lowpass", {{"cutoff", "6"}, {"order", "2"}});
  double expected_db = 20 * std::log10(zero_phase_butterworth_gain(2, cutoff, rate, 10));
  EXPECT_NEAR(expected_db, -30.4, 0.1);  // the design's own figure
  EXPECT_NEAR(20 * std::log10(amplitude_in_middle(ten) / amplitude_in_middle(ten_in)), expected_db, 0.1);
  Clip one_in = signal_clip(rate, 600, sine(1));
  Clip one = apply(one_in, "lowpass", {{"cutoff", "6"}, {"order", "2"}});
  EXPECT_NEAR(amplitude_in_middle(one) / amplitude_in_middle(one_in), 1.0, 0.01);
}

TEST(Lowpass, EdgesNeitherJumpNorSag) {
  Clip constant = apply(signal_clip(30, 100, [](double) { return 2.5; }), "lowpass", {{"cutoff", "3"}});
  for (int f = 0; f < 100; ++f) EXPECT_NEAR(constant.motion.translation(f, 0).x(), 2.5, 1e-12) << f;
  // A ramp continues straight through the odd reflection: only a tiny start-up transient.
  Clip ramp = apply(signal_clip(30, 100, [](double t) { return 2 + 3 * t; }), "lowpass", {{"cutoff", "3"}});
  for (int f = 0; f < 100; ++f) EXPECT_NEAR(ramp.motion.translation(f, 0).x(), 2 + 3 * f / 30.0, 1e-5 * 10) << f;
}

TEST(Lowpass, SixHertzOnACmuClipHalvesJerkAndBarelyMovesJoints) {
  const Clip& in = cmu_jumps();
  Clip out = apply(in, "lowpass", {{"cutoff", "6"}});
  EXPECT_LT(jerk(out), 0.5 * jerk(in));
  WorldError e = world_position_error(in, out);
  EXPECT_LT(e.mean * in.metadata.metres_per_unit, 0.015);
}

TEST(Savgol, PolynomialOfItsOrderPassesExactly) {
  auto cubic = [](double t) { return 1 - 2 * t + 0.5 * t * t - 0.25 * t * t * t; };
  Clip out = apply(signal_clip(30, 50, cubic), "savgol", {{"window", "11"}, {"order", "3"}});
  for (int f = 0; f < 50; ++f) EXPECT_NEAR(out.motion.translation(f, 0).x(), cubic(f / 30.0), 1e-9) << f;
}

TEST(Savgol, SmoothsACmuClip) {
  Clip out = apply(cmu_jumps(), "savgol", {{"window", "15"}, {"order", "3"}});
  EXPECT_LT(jerk(out), 0.5 * jerk(cmu_jumps()));
}

TEST(Trim, FramesAndTimesAreHalfOpen) {
  Clip a = apply(cmu_walk(), "trim", {{"start", "10"}, {"end", "20"}});
  EXPECT_EQ(a.motion.frame_count(), 10);
  EXPECT_EQ(a.motion.rotation(0, 3).coeffs(), cmu_walk().motion.rotation(10, 3).coeffs());
  Clip b = apply(cmu_walk(), "trim", {{"start-time", "0.5"}, {"end-time", "1.0"}});
  EXPECT_EQ(b.motion.frame_count(), 60);
  EXPECT_EQ(b.motion.translation(0, 0), cmu_walk().motion.translation(60, 0));
}

TEST(Mirror, TwiceIsTheIdentity) {
  for (const Clip* clip : {&cmu_jumps(), &daz_run()}) {
    Clip twice = apply(apply(*clip, "mirror"), "mirror");
    EXPECT_LT(world_position_error(*clip, twice).max, 1e-9);
    for (int f = 0; f < clip->motion.frame_count(); f += 37)
      for (int j = 0; j < clip->skeleton.size(); ++j)
        EXPECT_LT(rotation_distance(clip->motion.rotation(f, j), twice.motion.rotation(f, j)), 1e-9);
  }
}

TEST(Mirror, LeftTakesTheReflectedPathOfRight) {
  const Clip& in = cmu_walk();
  Clip out = apply(in, "mirror", {{"axis", "x"}});
  auto p = world_positions(in), q = world_positions(out);
  const auto n = static_cast<std::size_t>(in.skeleton.size());
  const std::size_t lfoot = static_cast<std::size_t>(in.skeleton.find("lfoot")),
                    rfoot = static_cast<std::size_t>(in.skeleton.find("rfoot"));
  for (std::size_t f = 0; f < p.size() / n; f += 20) {
    Vec3 reflected = p[f * n + rfoot];
    reflected.x() = -reflected.x();
    EXPECT_LT((q[f * n + lfoot] - reflected).norm(), 1e-9);
  }
  auto pairs = mirror_pairs(in.skeleton);
  EXPECT_EQ(in.skeleton[pairs.partner[lfoot]].name, "rfoot");
  EXPECT_EQ(pairs.side[lfoot], 1);
  EXPECT_EQ(in.skeleton[pairs.partner[static_cast<std::size_t>(in.skeleton.find("lowerback"))]].name, "lowerback");
}

TEST(Units, ConvertsLengthsNotSize) {
  Clip m = apply(cmu_walk(), "units", {{"to", "m"}});
  EXPECT_DOUBLE_EQ(m.metadata.metres_per_unit, 1.0);
  auto a = world_positions(cmu_walk()), b = world_positions(m);
  EXPECT_LT((b[500] - a[500] * cmu_walk().metadata.metres_per_unit).norm(), 1e-12);
  Clip big = apply(cmu_walk(), "scale", {{"factor", "2"}});
  EXPECT_LT((world_positions(big)[500] - 2 * a[500]).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(big.metadata.metres_per_unit, cmu_walk().metadata.metres_per_unit);
}

TEST(Axis, ZUpAndBackKeepsPositionsAndChannelValues) {
  Clip z = apply(cmu_walk(), "axis", {{"up", "z"}});
  EXPECT_EQ(z.metadata.up, UpAxis::z);
  auto a = world_positions(cmu_walk()), b = world_positions(z);
  EXPECT_LT((b[300] - Vec3(a[300].x(), -a[300].z(), a[300].y())).norm(), 1e-9);  // y up becomes z up
  double before[3], after[3];
  const int j = cmu_walk().skeleton.find("lfemur");
  channel_values(cmu_walk().skeleton[j], cmu_walk().motion.rotation(9, j), before);
  channel_values(z.skeleton[j], z.motion.rotation(9, j), after);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(before[k], after[k], 1e-9);
  Clip y = apply(z, "axis", {{"up", "y"}});
  EXPECT_LT(world_position_error(cmu_walk(), y).max, 1e-9);
}

TEST(Root, StartsAtTheOriginFacingPlusZ) {
  for (const std::string facing : {"+z", "-x"}) {
    Clip out = apply(cmu_walk(), "root", {{"origin", "first"}, {"facing", facing}});
    auto p = world_positions(out.skeleton, out.motion, 0, 1);
    EXPECT_NEAR(p[0].x(), 0, 1e-9);
    EXPECT_NEAR(p[0].z(), 0, 1e-9);
    EXPECT_NEAR(p[0].y(), world_positions(cmu_walk().skeleton, cmu_walk().motion, 0, 1)[0].y(), 1e-9);
    // The hips' left-to-right axis is now perpendicular to the facing direction.
    Vec3 left = p[static_cast<std::size_t>(out.skeleton.find("lfemur"))] - p[static_cast<std::size_t>(out.skeleton.find("rfemur"))];
    Vec3 forward = left.normalized().cross(Vec3::UnitY());
    Vec3 wanted = facing == "+z" ? Vec3::UnitZ() : Vec3(-1, 0, 0);
    EXPECT_GT(forward.dot(wanted), 0.9);
  }
}

TEST(Retarget, PresetsKeepTheWorldPositionsOfTheMappedJoints) {
  const Clip& asf = cmu_walk();
  Clip rig = apply(asf, "retarget", {{"map", "cmu-asf"}});
  ASSERT_EQ(rig.skeleton.size(), 19);
  EXPECT_EQ(rig.skeleton[0].name, "Hips");
  auto a = world_positions(asf), b = world_positions(rig);
  const std::size_t na = static_cast<std::size_t>(asf.skeleton.size()), nb = 19;
  for (std::size_t f = 0; f < a.size() / na; f += 10) {
    EXPECT_LT((b[f * nb + static_cast<std::size_t>(rig.skeleton.find("LeftHand"))] -
               a[f * na + static_cast<std::size_t>(asf.skeleton.find("lwrist"))])
                  .norm(),
              1e-9);
    EXPECT_LT((b[f * nb + static_cast<std::size_t>(rig.skeleton.find("Neck1"))] -
               a[f * na + static_cast<std::size_t>(asf.skeleton.find("upperneck"))])
                  .norm(),
              1e-9);
  }
  // Daz: the toes come from the foot's End Site; auto finds the preset.
  Clip daz = apply(daz_run(), "retarget");
  ASSERT_EQ(daz.skeleton.size(), 19);
  auto tips = world_end_sites(daz_run().skeleton, daz_run().motion, 5, 6);
  auto d = world_positions(daz.skeleton, daz.motion, 5, 6);
  int lfoot = daz_run().skeleton.find("lFoot");
  int tip_index = 0;
  for (int j = 0; j < lfoot; ++j) tip_index += daz_run().skeleton[j].end_site ? 1 : 0;
  EXPECT_LT((d[static_cast<std::size_t>(daz.skeleton.find("LeftToeBase"))] - tips[static_cast<std::size_t>(tip_index)]).norm(), 1e-9);
}

TEST(Retarget, MapFileAndMissingJointsNamed) {
  auto dir = test::temp_dir();
  test::write_file(dir / "map.txt", "# target source\nPelvis root\nKnee ltibia\nFoot lfoot\n");
  Clip small = apply(cmu_walk(), "retarget", {{"map", (dir / "map.txt").string()}});
  ASSERT_EQ(small.skeleton.size(), 3);
  EXPECT_EQ(small.skeleton[1].name, "Knee");
  EXPECT_EQ(small.skeleton[1].parent, 0);
  test::write_file(dir / "bad.txt", "Pelvis root\nKnee lknee\nFoot lankle\n");
  Error e = error_of([&] { apply(cmu_walk(), "retarget", {{"map", (dir / "bad.txt").string()}}); });
  EXPECT_NE(e.message().find("joints not in the skeleton: lknee (for Knee), lankle (for Foot)"), std::string::npos) << e.message();
  Error preset = error_of([&] { apply(daz_run(), "retarget", {{"map", "cmu-asf"}}); });
  EXPECT_NE(preset.message().find("root (for Hips)"), std::string::npos);
}

// World positions of the clip's joints, the first `skip` joints left out.
std::vector<Vec3> positions_below(const Clip& clip, int skip) {
  std::vector<Vec3> all = world_positions(clip), out;
  const int joints = clip.skeleton.size();
  for (std::size_t i = 0; i < all.size(); ++i)
    if (static_cast<int>(i % static_cast<std::size_t>(joints)) >= skip) out.push_back(all[i]);
  return out;
}

TEST(RootMotion, SplitPutsTheGroundPathAndHeadingOnANewTopJointAndKeepsTheBody) {
  const Clip& walk = cmu_walk();
  Clip split = apply(walk, "root-motion");
  ASSERT_EQ(split.skeleton.size(), walk.skeleton.size() + 1);
  // CMU's root is called root: the new joint takes the other default name.
  EXPECT_EQ(split.skeleton[0].name, "root_motion");
  EXPECT_EQ(split.skeleton[0].channels, (std::vector<Channel>{Channel::tx, Channel::ty, Channel::tz, Channel::ry}));
  EXPECT_EQ(split.skeleton[1].name, "root");
  EXPECT_EQ(split.skeleton[1].parent, 0);
  for (int j = 2; j < split.skeleton.size(); ++j) EXPECT_EQ(split.skeleton[j].parent, walk.skeleton[j - 1].parent + 1);
  // Every joint of the body stays where it was.
  auto before = world_positions(walk), after = positions_below(split, 1);
  ASSERT_EQ(before.size(), after.size());
  double worst = 0;
  for (std::size_t i = 0; i < before.size(); ++i) worst = std::max(worst, (before[i] - after[i]).norm());
  EXPECT_LT(worst, 1e-9 * rest_height(walk.skeleton, UpAxis::y));
  // The top joint runs on the ground under the hips; the hips move in place above it.
  const Motion& m = split.motion;
  const int top = m.track_of(0), hips = m.track_of(1);
  for (int f = 0; f < m.frame_count(); ++f) {
    EXPECT_EQ(m.translation(f, top).y(), 0);
    EXPECT_NEAR(m.translation(f, hips).x(), 0, 1e-12);
    EXPECT_NEAR(m.translation(f, hips).z(), 0, 1e-12);
    EXPECT_GT(m.translation(f, hips).y(), 10);  // 07_01's hips stand about 16 CMU units high
  }
  // The walk goes along +z, and the heading (0 facing +z, CMU's rest pose) follows it.
  const Vec3 travel = m.translation(m.frame_count() - 1, top) - m.translation(0, top);
  double mean_heading = 0;
  for (int f = 0; f < m.frame_count(); ++f) mean_heading += heading_angle(m.rotation(f, 0), Vec3::UnitY(), 0);
  mean_heading /= m.frame_count();
  EXPECT_NEAR(radians_to_degrees(mean_heading), radians_to_degrees(std::atan2(travel.x(), travel.z())), 10);
}

TEST(RootMotion, MergeAfterSplitGivesTheClipBack) {
  Clip z_up = apply(cmu_walk(), "axis", {{"up", "z"}});
  for (const Clip* source : {&cmu_walk(), &daz_run(), static_cast<const Clip*>(&z_up)}) {
    Clip split = apply(*source, "root-motion", {{"name", "Trajectory"}});
    EXPECT_EQ(split.skeleton[0].name, "Trajectory");
    EXPECT_EQ(split.skeleton[0].channels.back(), source->metadata.up == UpAxis::y ? Channel::ry : Channel::rz);
    Clip back = apply(split, "root-motion", {{"mode", "merge"}});
    ASSERT_EQ(back.skeleton.size(), source->skeleton.size());
    for (int j = 0; j < back.skeleton.size(); ++j) {
      EXPECT_EQ(back.skeleton[j].name, source->skeleton[j].name);
      EXPECT_EQ(back.skeleton[j].parent, source->skeleton[j].parent);
      EXPECT_EQ(back.skeleton[j].offset, source->skeleton[j].offset);
      EXPECT_EQ(back.skeleton[j].channels, source->skeleton[j].channels);
    }
    EXPECT_EQ(back.motion.translated_joints(), source->motion.translated_joints());
    EXPECT_LT(world_position_error(*source, back).max, 1e-9 * rest_height(source->skeleton, source->metadata.up));
    double worst_angle = 0;
    for (int f = 0; f < back.motion.frame_count(); ++f)
      worst_angle = std::max(worst_angle, back.motion.rotation(f, 0).angularDistance(source->motion.rotation(f, 0)));
    EXPECT_LT(worst_angle, 1e-12);
  }
}

TEST(RootMotion, TheTopJointSurvivesBvhAndGltfFiles) {
  // Engines read the trajectory as a joint of the file: a BVH top joint, a glTF root node.
  const auto dir = test::temp_dir();
  const Clip split = apply(cmu_walk(), "root-motion");
  const double height_metres = rest_height(cmu_walk().skeleton, UpAxis::y) * cmu_walk().metadata.metres_per_unit;
  for (const std::string name : {"walk.bvh", "walk.glb"}) {
    const Clip read = test::import_path(test::export_path(split, dir / name));
    ASSERT_EQ(read.skeleton.size(), split.skeleton.size()) << name;
    EXPECT_EQ(read.skeleton[0].name, "root_motion") << name;
    EXPECT_EQ(read.skeleton[1].parent, 0) << name;
    const Clip back = to_metres(apply(read, "root-motion", {{"mode", "merge"}}));  // glTF stores metres
    EXPECT_LT(world_position_error(to_metres(cmu_walk()), back).max, 1e-5 * height_metres) << name;
  }
}

TEST(RootMotion, WithoutHeadingTheTopJointOnlyMoves) {
  Clip split = apply(daz_run(), "root-motion", {{"heading", "false"}});
  EXPECT_EQ(split.skeleton[0].name, "root");
  EXPECT_EQ(split.skeleton[0].channels, (std::vector<Channel>{Channel::tx, Channel::ty, Channel::tz}));
  for (int f = 0; f < split.motion.frame_count(); f += 7) {
    EXPECT_EQ(split.motion.rotation(f, 0).coeffs(), Quat::Identity().coeffs());
    EXPECT_EQ(split.motion.rotation(f, 1).coeffs(), daz_run().motion.rotation(f, 0).coeffs());
  }
}

TEST(RootMotion, WhatCannotBeSplitOrMergedIsSaid) {
  Error taken = error_of([] { apply(cmu_walk(), "root-motion", {{"name", "lfemur"}}); });
  EXPECT_EQ(taken.code(), ErrorCode::usage);
  EXPECT_NE(taken.message().find("already has a joint named 'lfemur'"), std::string::npos) << taken.message();
  // CMU's root has three children (both hips and the lower back): nothing to fold into.
  Error three = error_of([] { apply(cmu_walk(), "root-motion", {{"mode", "merge"}}); });
  EXPECT_NE(three.message().find("folds the top joint 'root' into its only child; it has 3 children"), std::string::npos)
      << three.message();
  Clip two_roots = cmu_walk();
  two_roots.skeleton[1].parent = -1;
  Error roots = error_of([&] { apply(two_roots, "root-motion"); });
  EXPECT_NE(roots.message().find("needs a clip with one root joint; this one has 2 (root, lhipjoint)"), std::string::npos)
      << roots.message();
}

// The column of `joint` in the clip's contacts, as a string of 0s and 1s per frame.
std::string contact_track(const Clip& clip, const std::string& joint) {
  const auto& names = clip.contacts.joints;
  const auto k = static_cast<std::size_t>(std::find(names.begin(), names.end(), joint) - names.begin());
  if (k == names.size()) return "(no column " + joint + ")";
  std::string out;
  for (int f = 0; f < clip.motion.frame_count(); ++f) out += clip.contacts.at(f, k) ? '1' : '0';
  return out;
}

int runs_of(const std::string& track, char value) {
  int runs = 0;
  for (std::size_t i = 0; i < track.size(); ++i) runs += track[i] == value && (i == 0 || track[i - 1] != value);
  return runs;
}

TEST(Contacts, AgreeWithHandLabelledFramesOfACmuWalk) {
  const Clip walk = apply(cmu_walk(), "contacts");
  EXPECT_EQ(walk.contacts.joints, (std::vector<std::string>{"lfoot", "ltoes", "rfoot", "rtoes"}));
  const std::string lfoot = contact_track(walk, "lfoot"), ltoes = contact_track(walk, "ltoes");
  const std::string rfoot = contact_track(walk, "rfoot"), rtoes = contact_track(walk, "rtoes");
  // tests/filters/07_01_contacts.csv: frame,left,right; 1 heel or toe down, 0 in the air, empty unlabelled.
  std::istringstream labels(test::read_file(test::fs::path(MTK_SOURCE_DIR) / "tests/filters/07_01_contacts.csv"));
  int labelled = 0, agreed = 0, in_air = 0;
  std::string line, disagreements;
  while (std::getline(labels, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("frame", 0) == 0) continue;
    const std::size_t a = line.find(','), b = line.find(',', a + 1);
    const auto f = static_cast<std::size_t>(std::stoi(line.substr(0, a)));
    const std::string left = line.substr(a + 1, b - a - 1), right = line.substr(b + 1);
    for (const auto& [label, heel, toe, side] : {std::tuple{left, &lfoot, &ltoes, "left"}, std::tuple{right, &rfoot, &rtoes, "right"}}) {
      if (label.empty()) continue;
      const char found = (*heel)[f] == '1' || (*toe)[f] == '1' ? '1' : '0';
      ++labelled;
      in_air += label == "0";
      if (found == label[0])
        ++agreed;
      else
        disagreements += std::string(" ") + side + "@" + std::to_string(f);
    }
  }
  ASSERT_GE(labelled, 40);
  ASSERT_GE(in_air, 12);  // the labels test both answers
  EXPECT_GE(agreed, labelled - 2) << "disagree at" << disagreements;
  // A walk of two and a half strides: each foot lands and lifts at least twice, and a
  // contact neither flickers nor splits (no run shorter than the minimum duration).
  for (const std::string* track : {&lfoot, &rfoot}) {
    EXPECT_GE(runs_of(*track, '1'), 2) << *track;
    EXPECT_GE(runs_of(*track, '0'), 2) << *track;
    EXPECT_EQ(track->find("101"), std::string::npos) << *track;
    EXPECT_EQ(track->find("010"), std::string::npos) << *track;
  }
}

// A foot of one joint resting on the floor with `jitter` metres of noise, lifted in the air
// over frames [lift_begin, lift_end).
Clip resting_foot(double jitter, int lift_begin, int lift_end) {
  Clip clip;
  clip.skeleton.joints = {Joint{"foot", -1, Vec3::Zero(), {Channel::tx, Channel::ty, Channel::tz}}};
  clip.motion = Motion(240, 1, 120, {0});
  std::mt19937 random(7);
  std::uniform_real_distribution<double> noise(-jitter, jitter);
  for (int f = 0; f < 240; ++f) {
    const double lifted = f >= lift_begin && f < lift_end ? 0.2 : 0.0;
    clip.motion.translation(f, 0) = Vec3(0, 0.045 + lifted + noise(random), 0);
  }
  return clip;
}

TEST(Contacts, HysteresisAndTheMinimumDurationKeepAContactWhole) {
  // +-3 cm of noise: up to 6 cm above the lowest the foot gets, across the 5 cm threshold.
  // Flags straight from the thresholds flicker; hysteresis holds the contact, and a 4-frame
  // lift (33 ms) is shorter than the minimum duration, so it is filled.
  const Clip noisy = resting_foot(0.03, 100, 104);
  const OptionValues raw{{"joints", "foot"}, {"hysteresis", "1"}, {"min_duration", "0"}, {"speed", "100"}};
  const std::string flickers = contact_track(apply(noisy, "contacts", raw), "foot");
  EXPECT_GE(runs_of(flickers, '0'), 3) << flickers;
  const std::string whole = contact_track(apply(noisy, "contacts", {{"joints", "foot"}, {"speed", "100"}}), "foot");
  EXPECT_EQ(whole, std::string(240, '1'));
  // A lift of 20 frames is a real step (the frames either side of the jump move fast).
  const std::string stepped = contact_track(apply(resting_foot(0, 100, 120), "contacts", {{"joints", "foot"}}), "foot");
  EXPECT_EQ(stepped.substr(0, 99), std::string(99, '1'));
  EXPECT_EQ(stepped.substr(102, 16), std::string(16, '0'));
  EXPECT_EQ(stepped.substr(122), std::string(118, '1'));
}

TEST(Contacts, TrimResampleMirrorAndRetargetKeepThemInStep) {
  const Clip walk = apply(cmu_walk(), "contacts");
  const std::string lfoot = contact_track(walk, "lfoot"), rfoot = contact_track(walk, "rfoot");
  EXPECT_EQ(contact_track(apply(walk, "trim", {{"start", "50"}, {"end", "150"}}), "lfoot"), lfoot.substr(50, 100));
  const std::string quarter = contact_track(apply(walk, "resample", {{"fps", "30"}}), "lfoot");
  ASSERT_EQ(quarter.size(), 79u);
  for (std::size_t k = 0; k < quarter.size(); ++k) EXPECT_EQ(quarter[k], lfoot[4 * k]) << k;
  // Mirrored, the left foot walks as the right did.
  const Clip mirrored = apply(walk, "mirror");
  EXPECT_EQ(contact_track(mirrored, "lfoot"), rfoot);
  EXPECT_EQ(contact_track(mirrored, "rfoot"), lfoot);
  // Retargeted onto the feature rig, the columns take the rig's names.
  const Clip rig = apply(walk, "retarget", {{"map", "cmu-asf"}});
  EXPECT_EQ(rig.contacts.joints, (std::vector<std::string>{"LeftFoot", "LeftToeBase", "RightFoot", "RightToeBase"}));
  EXPECT_EQ(contact_track(rig, "LeftFoot"), lfoot);
  EXPECT_TRUE(problems(rig).empty());
  // Named joints and End Sites; the Daz run's toes are its feet's End Sites.
  const Clip run = apply(daz_run(), "contacts");
  EXPECT_EQ(run.contacts.joints, (std::vector<std::string>{"lFoot", "lFoot@end", "rFoot", "rFoot@end"}));
  EXPECT_EQ(apply(daz_run(), "contacts", {{"joints", "lFoot@end;rFoot"}}).contacts.joints,
            (std::vector<std::string>{"lFoot@end", "rFoot"}));
}

TEST(Contacts, WrittenAsCsvColumns) {
  const Clip walk = apply(cmu_walk(), "contacts");
  const std::string csv = test::export_text(walk, "csv", {{"hierarchy", "false"}});
  std::istringstream lines(csv);
  std::string header, row;
  std::getline(lines, header);
  EXPECT_NE(header.find(",contact.lfoot,contact.ltoes,contact.rfoot,contact.rtoes"), std::string::npos) << header.substr(0, 200);
  std::string lfoot;
  while (std::getline(lines, row)) {
    // The fourth column from the end is the left heel.
    std::size_t end = row.size();
    for (int k = 0; k < 3; ++k) end = row.rfind(',', end - 1);
    lfoot += row[row.rfind(',', end - 1) + 1];
  }
  EXPECT_EQ(lfoot, contact_track(walk, "lfoot"));
}

TEST(Contacts, UnknownJointsAndMapsWithoutFeetAreSaid) {
  Error unknown = error_of([] { apply(cmu_walk(), "contacts", {{"joints", "lfoot;lheel"}}); });
  EXPECT_EQ(unknown.code(), ErrorCode::usage);
  EXPECT_NE(unknown.message().find("the clip has no joint 'lheel'"), std::string::npos) << unknown.message();
  const auto dir = test::temp_dir();
  test::write_file(dir / "arms.txt", "Hips root\nLeftHand lwrist\n");
  Error no_feet = error_of([&] { apply(cmu_walk(), "contacts", {{"map", (dir / "arms.txt").string()}}); });
  EXPECT_NE(no_feet.message().find("names no feet"), std::string::npos) << no_feet.message();
}

TEST(RetargetCharacter, OntoItsOwnSkeletonIsTheIdentity) {
  // The character is the ASF the walk was read with; every joint drives itself.
  const Clip self = apply(cmu_walk(), "retarget", {{"to", test::sample("07.asf").string()}});
  ASSERT_EQ(self.skeleton.size(), cmu_walk().skeleton.size());
  const WorldError e = world_position_error(cmu_walk(), self);
  EXPECT_EQ(e.compared_joints, cmu_walk().skeleton.size());
  EXPECT_LT(e.max, 1e-6 * rest_height(cmu_walk().skeleton, UpAxis::y)) << e.joint << " @ " << e.frame;
}

TEST(RetargetCharacter, ACharacterNoMapFitsIsNamedWithTheOptionToGive) {
  const auto dir = test::temp_dir();
  // A BVH character of three joints whose names match no preset.
  test::write_file(
      dir / "odd.bvh",
      "HIERARCHY\nROOT pelvis\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
      " JOINT knee\n {\n  OFFSET 0 -40 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 -40 0\n  }\n"
      " }\n}\nMOTION\nFrames: 1\nFrame Time: 0.0333333\n0 90 0 0 0 0 0 0 0\n");
  Error e = error_of([&] { apply(cmu_walk(), "retarget", {{"to", (dir / "odd.bvh").string()}}); });
  EXPECT_NE(e.message().find("no retarget preset fits"), std::string::npos) << e.message();
  EXPECT_NE(e.message().find("pass to_map="), std::string::npos) << e.message();
  EXPECT_NE(std::string(e.what()).find("odd.bvh"), std::string::npos) << e.what();
}

// World positions (metres) of a rig joint through a map, frames x 1.
std::vector<Vec3> rig_track(const Clip& clip, const JointMap& map, const char* rig_joint) {
  std::string name;
  for (const auto& [rig, source] : map)
    if (rig == rig_joint) name = source;
  const JointSource s = find_joint_source(clip.skeleton, name);
  const auto joints = static_cast<std::size_t>(clip.skeleton.size());
  std::vector<Vec3> all = world_positions(clip), ends = world_end_sites(clip.skeleton, clip.motion, 0, clip.motion.frame_count());
  std::size_t end_index = 0, end_count = 0;
  for (int j = 0; j < clip.skeleton.size(); ++j) {
    if (j == s.joint) end_index = end_count;
    end_count += clip.skeleton[j].end_site ? 1 : 0;
  }
  std::vector<Vec3> out;
  for (int f = 0; f < clip.motion.frame_count(); ++f) {
    const auto ff = static_cast<std::size_t>(f);
    out.push_back((s.end_site ? ends[ff * end_count + end_index] : all[ff * joints + static_cast<std::size_t>(s.joint)]) *
                  clip.metadata.metres_per_unit);
  }
  return out;
}

// Mean horizontal speed (m/s) of the toes over the frames the source's toes are planted.
double toe_slide(const Clip& clip, const JointMap& map, const std::vector<std::vector<unsigned char>>& planted) {
  double sum = 0;
  int n = 0;
  const char* toes[2] = {"LeftToeBase", "RightToeBase"};
  const Vec3 up = clip.metadata.up == UpAxis::y ? Vec3::UnitY() : Vec3::UnitZ();
  for (int side = 0; side < 2; ++side) {
    const std::vector<Vec3> p = rig_track(clip, map, toes[side]);
    for (std::size_t f = 1; f < p.size(); ++f)
      if (planted[static_cast<std::size_t>(side)][f] && planted[static_cast<std::size_t>(side)][f - 1]) {
        Vec3 d = p[f] - p[f - 1];
        d -= d.dot(up) * up;
        sum += d.norm() * clip.motion.frame_rate;
        ++n;
      }
  }
  return n ? sum / n : 0.0;
}

TEST(RetargetCharacter, CmuOntoMixamoBandaiNamcoCharacterCreatorAndCesiumMan) {
  const auto data = test::shared_data();
  if (!data) GTEST_SKIP() << "../shared/data not found";
  // Presets map the first three; CesiumMan's unnamed glTF nodes are matched by shape.
  const fs::path targets[] = {*data / "bvh-misc/ganimator/mixamo_Joe_Walk-In-Circle.bvh",
                              *data / "bvh-misc/bandai-namco-1/dataset-1_walk_normal_001.bvh",
                              *data / "bvh-misc/iclone-cmu-ccrig/007_01.bvh", *data / "gltf/CesiumMan.gltf"};
  const char* bones[][2] = {{"LeftUpLeg", "LeftLeg"},      {"LeftLeg", "LeftFoot"},     {"LeftFoot", "LeftToeBase"},
                            {"RightUpLeg", "RightLeg"},    {"RightLeg", "RightFoot"},   {"RightFoot", "RightToeBase"},
                            {"LeftArm", "LeftForeArm"},    {"LeftForeArm", "LeftHand"}, {"RightArm", "RightForeArm"},
                            {"RightForeArm", "RightHand"}, {"Neck1", "Head"},           {"Spine1", "Neck1"}};
  for (const Clip* source : {&cmu_jumps(), &cmu_walk()}) {
    const JointMap source_map = joint_map(*source, "auto");
    // The source's planted toes, for foot skating.
    const Clip with_contacts = apply(*source, "contacts", {{"joints", "ltoes;rtoes"}});
    std::vector<std::vector<unsigned char>> planted(2);
    for (int f = 0; f < source->motion.frame_count(); ++f)
      for (std::size_t k = 0; k < 2; ++k) planted[k].push_back(with_contacts.contacts.at(f, k) ? 1 : 0);
    const double source_slide = toe_slide(*source, source_map, planted);
    for (const fs::path& target : targets) {
      const Clip character = test::import_path(target);
      const Clip out = apply(*source, "retarget", {{"to", target.string()}});
      // Exactly the character's skeleton.
      ASSERT_EQ(out.skeleton.size(), character.skeleton.size()) << target;
      for (int j = 0; j < out.skeleton.size(); ++j) {
        EXPECT_EQ(out.skeleton[j].name, character.skeleton[j].name);
        EXPECT_EQ(out.skeleton[j].parent, character.skeleton[j].parent);
        EXPECT_EQ(out.skeleton[j].offset, character.skeleton[j].offset);
        EXPECT_EQ(out.skeleton[j].end_site, character.skeleton[j].end_site);
      }
      EXPECT_EQ(out.metadata.metres_per_unit, character.metadata.metres_per_unit);
      EXPECT_EQ(out.motion.frame_count(), source->motion.frame_count());
      // The mapped bones point as the source's do.
      const JointMap target_map = joint_map(character, "auto");
      double sum = 0;
      int n = 0;
      for (const auto& [from, to] : bones) {
        const auto a = rig_track(*source, source_map, from), b = rig_track(*source, source_map, to);
        const auto c = rig_track(out, target_map, from), d = rig_track(out, target_map, to);
        for (std::size_t f = 0; f < a.size(); f += 5) {
          sum += radians_to_degrees(std::acos(std::clamp((b[f] - a[f]).normalized().dot((d[f] - c[f]).normalized()), -1.0, 1.0)));
          ++n;
        }
      }
      EXPECT_LT(sum / n, 5.0) << source->metadata.name << " onto " << target;
      // Planted toes slide no more than the source's (+2 cm/s): the IK pass on the legs keeps
      // them planted whatever the character's proportions.
      const double slide = toe_slide(out, target_map, planted);
      EXPECT_LT(slide, source_slide + 0.02) << source->metadata.name << " onto " << target << ": source " << source_slide;
      // Feet on the floor: in no more frames than in the character's own motion is the lowest
      // foot joint more than 5% of its height above the clip's floor (the clip's lowest foot
      // point, and the ground plane). Onto Mixamo's walk a quarter of the frames floated.
      const auto floating = [](const Clip& clip, const JointMap& map) {
        const int up = clip.metadata.up == UpAxis::z ? 2 : 1;
        const double height = rest_height(clip.skeleton, clip.metadata.up);
        std::vector<double> lowest(static_cast<std::size_t>(clip.motion.frame_count()), INFINITY);
        for (const char* name : {"LeftFoot", "LeftToeBase", "RightFoot", "RightToeBase"}) {
          const std::vector<Vec3> p = rig_track(clip, map, name);
          for (std::size_t f = 0; f < p.size(); ++f) lowest[f] = std::min(lowest[f], p[f][up]);
        }
        const double floor = std::min(0.0, *std::min_element(lowest.begin(), lowest.end()));
        return static_cast<double>(std::count_if(lowest.begin(), lowest.end(), [&](double h) { return h - floor > 0.05 * height; })) /
               static_cast<double>(lowest.size());
      };
      const double out_floating = floating(out, target_map), own_floating = floating(character, target_map);
      if (character.motion.frame_count() > 1) EXPECT_LE(out_floating, own_floating + 0.02) << source->metadata.name << " onto " << target;
      std::cout << source->metadata.name << " onto " << target.filename() << ": bone directions " << sum / n << " deg, toe slide " << slide
                << " m/s (source " << source_slide << "), feet off the floor in " << 100 * out_floating << "% of frames (its own motion "
                << 100 * own_floating << "%)\n";
    }
  }
}

TEST(RetargetCharacter, LockedFeetHoldStillAndTheIkPassIsWhatPlantsThem) {
  const auto data = test::shared_data();
  if (!data) GTEST_SKIP() << "../shared/data not found";
  const fs::path mixamo = *data / "bvh-misc/ganimator/mixamo_Joe_Walk-In-Circle.bvh";
  const Clip& walk = cmu_walk();
  const Clip with_contacts = apply(walk, "contacts", {{"joints", "ltoes;rtoes"}});
  std::vector<std::vector<unsigned char>> planted(2);
  for (int f = 0; f < walk.motion.frame_count(); ++f)
    for (std::size_t k = 0; k < 2; ++k) planted[k].push_back(with_contacts.contacts.at(f, k) ? 1 : 0);
  const double source_slide = toe_slide(walk, joint_map(walk, "auto"), planted);
  auto slide = [&](const char* mode) {
    const Clip out = apply(walk, "retarget", {{"to", mixamo.string()}, {"plant_feet", mode}});
    return toe_slide(out, joint_map(out, "auto"), planted);
  };
  const double locked = slide("lock"), off = slide("off");
  EXPECT_LT(locked, 0.2 * source_slide) << "source " << source_slide;
  // Without the IK pass the character's other proportions make the toes slide more.
  EXPECT_GT(off, source_slide + 0.01) << "source " << source_slide;
  std::cout << "toe slide: source " << source_slide << ", lock " << locked << ", off " << off << " m/s\n";
}

TEST(RetargetCharacter, TheSavedMatchedMapPassedBackGivesTheSameClip) {
  const auto data = test::shared_data();
  if (!data) GTEST_SKIP() << "../shared/data not found";
  const fs::path cesium = *data / "gltf/CesiumMan.gltf";
  const auto dir = test::temp_dir();
  const fs::path saved = dir / "cesium.map";
  const Clip matched = apply(cmu_walk(), "retarget", {{"to", cesium.string()}, {"save_to_map", saved.string()}});
  ASSERT_TRUE(fs::exists(saved));
  const Clip mapped = apply(cmu_walk(), "retarget", {{"to", cesium.string()}, {"to_map", saved.string()}});
  const WorldError e = world_position_error(matched, mapped);
  EXPECT_EQ(e.max, 0.0) << e.joint << " @ " << e.frame;
  // The file is a map file a user can read: one "Target Source" line per rig joint.
  const std::string text = read_text_file(saved);
  EXPECT_NE(text.find("LeftUpLeg    nodes[3]\n"), std::string::npos) << text;
}

TEST(RetargetCharacter, ACharacterFileChangedSinceTheLastClipIsReadAgain) {
  const auto data = test::shared_data();
  if (!data) GTEST_SKIP() << "../shared/data not found";
  // The filter keeps the characters it read; a file rewritten in between must not be served
  // from that cache.
  const auto dir = test::temp_dir();
  const fs::path character = dir / "character.bvh";
  fs::copy_file(test::sample("09_06.bvh"), character);
  const Clip first = apply(cmu_walk(), "retarget", {{"to", character.string()}});
  EXPECT_EQ(first.skeleton.size(), test::import_path(test::sample("09_06.bvh")).skeleton.size());
  const fs::path mixamo = *data / "bvh-misc/ganimator/mixamo_Joe_Walk-In-Circle.bvh";
  fs::copy_file(mixamo, character, fs::copy_options::overwrite_existing);
  const Clip second = apply(cmu_walk(), "retarget", {{"to", character.string()}});
  EXPECT_EQ(second.skeleton.size(), test::import_path(mixamo).skeleton.size());
}

TEST(RetargetCharacter, ARootBoneAboveTheHipsCarriesTheirPathOnTheGround) {
  const auto data = test::shared_data();
  if (!data) GTEST_SKIP() << "../shared/data not found";
  // Bandai Namco's joint_Root sits above Hips: it follows the walk on the floor instead of
  // staying at the origin with the body walking away from it.
  const fs::path bandai = *data / "bvh-misc/bandai-namco-1/dataset-1_walk_normal_001.bvh";
  const Clip out = apply(cmu_walk(), "retarget", {{"to", bandai.string()}});
  const int root = out.skeleton.find("joint_Root"), hips = out.skeleton.find("Hips");
  ASSERT_GE(root, 0);
  ASSERT_EQ(out.skeleton[hips].parent, root);
  const std::vector<Vec3> world = world_positions(out);
  const auto joints = static_cast<std::size_t>(out.skeleton.size());
  const double metres = out.metadata.metres_per_unit;
  double farthest = 0, highest = 0;
  for (int f = 0; f < out.motion.frame_count(); ++f) {
    const Vec3 r = world[static_cast<std::size_t>(f) * joints + static_cast<std::size_t>(root)] * metres;
    const Vec3 h = world[static_cast<std::size_t>(f) * joints + static_cast<std::size_t>(hips)] * metres;
    farthest = std::max(farthest, Vec3(h.x() - r.x(), 0, h.z() - r.z()).norm());
    highest = std::max(highest, std::abs(r.y() - out.skeleton[root].offset.y() * metres));
  }
  EXPECT_LT(farthest, 1e-9) << "the root strays from under the hips";
  EXPECT_LT(highest, 1e-9) << "the root leaves its height";
}

// The skeletons the presets were written for, one per preset.
std::vector<std::pair<fs::path, std::string>> preset_skeletons(const fs::path& data) {
  return {{test::sample("07.asf"), "cmu-asf"},
          {test::sample("09_06.bvh"), "cmu-daz"},
          {data / "hdm05-asf-amc/bd/HDM_bd.asf", "hdm05"},
          {data / "cmu-bvh/cgspeed-motionbuilder/01/01_01.bvh", "cmu-mb"},
          {data / "cmu-bvh/cgspeed-3dsmax/102/102_01.bvh", "cmu-max"},
          {data / "bvh-misc/ganimator/mixamo_Joe_Walk-In-Circle.bvh", "mixamo"},
          {data / "bvh-misc/bandai-namco-1/dataset-1_walk_normal_001.bvh", "bandai-namco"},
          {data / "bvh-misc/iclone-cmu-ccrig/007_01.bvh", "cc-iclone"},
          {data / "bvh-misc/fairmotion/pfnn_hierarchy.bvh", "pfnn"},
          {data / "bvh-misc/pymo/AV_8Walk_Meredith_HVHA_Rep1.bvh", "pymo"},
          {data / "bvh-misc/20tab-bvh-python/test_mocapbank.bvh", "bvh-python"},
          {data / "bvh-misc/olafhaag-bvh-toolbox/walk01.bvh", "bvh-toolbox"}};
}

TEST(RigMatching, FindsWhatThePresetsSayOnTheirOwnSkeletons) {
  const auto data = test::shared_data();
  if (!data) GTEST_SKIP() << "../shared/data not found";
  for (const auto& [file, preset] : preset_skeletons(*data)) {
    if (!fs::exists(file)) continue;
    const Clip clip = test::import_path(file);
    std::string why;
    const auto matched = match_feature_rig(clip, &why);
    ASSERT_TRUE(matched) << file << ": " << why;
    const JointMap expected = joint_map(clip, preset);
    for (std::size_t r = 0; r < expected.size(); ++r) {
      const JointSource a = find_joint_source(clip.skeleton, (*matched)[r].second),
                        b = find_joint_source(clip.skeleton, expected[r].second);
      EXPECT_TRUE(a.joint == b.joint && a.end_site == b.end_site)
          << file << ": " << expected[r].first << " matched " << (*matched)[r].second << ", the preset says " << expected[r].second;
    }
  }
}

TEST(RigMatching, ALegsTreeAndAnUpperBodyTreeApartAreRefusedWithTheReason) {
  // Two roots: the hips with both legs, and a chest with arms and a head floating above.
  auto chain = [](const std::string& name, const std::string& offset, int depth) {
    std::string text, pad(static_cast<std::size_t>(depth), ' ');
    text +=
        pad + "JOINT " + name + "\n" + pad + "{\n" + pad + " OFFSET " + offset + "\n" + pad + " CHANNELS 3 Zrotation Xrotation Yrotation\n";
    return text;
  };
  auto limb = [&](const std::string& side, const std::string& first, const std::string& step) {
    return chain(side + "1", first, 1) + chain(side + "2", step, 2) + chain(side + "3", step, 3) + "    End Site\n    {\n     OFFSET " +
           step + "\n    }\n   }\n  }\n }\n";
  };
  const std::string bvh =
      "HIERARCHY\nROOT pelvis\n{\n OFFSET 0 90 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n" +
      limb("lleg", "10 0 0", "0 -30 0") + limb("rleg", "-10 0 0", "0 -30 0") +
      "}\nROOT chest\n{\n OFFSET 0 140 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n" +
      limb("larm", "15 0 0", "25 0 0") + limb("rarm", "-15 0 0", "-25 0 0") + limb("neck", "0 5 0", "0 8 0") +
      "}\nMOTION\nFrames: 1\nFrame Time: 0.0333333\n";
  // One frame at rest: each root's position and rotation, then three angles per joint.
  std::string values = "0 90 0 0 0 0";
  for (int k = 0; k < 6; ++k) values += " 0 0 0";
  values += " 0 140 0 0 0 0";
  for (int k = 0; k < 9; ++k) values += " 0 0 0";
  const auto dir = test::temp_dir();
  test::write_file(dir / "apart.bvh", bvh + values + "\n");
  const Clip clip = test::import_path(dir / "apart.bvh");
  std::string why;
  EXPECT_FALSE(match_feature_rig(clip, &why));
  EXPECT_NE(why.find("separate hierarchies"), std::string::npos) << why;
}

TEST(RigMatching, MatchesEveryAssortedBvhAndCesiumMan) {
  const auto data = test::shared_data();
  if (!data) GTEST_SKIP() << "../shared/data not found";
  std::vector<fs::path> files{*data / "gltf/CesiumMan.gltf"};
  for (const auto& entry : fs::recursive_directory_iterator(*data / "bvh-misc"))
    if (entry.path().extension() == ".bvh") files.push_back(entry.path());
  for (const fs::path& file : files) {
    const Clip clip = test::import_path(file);
    std::string why;
    const auto matched = match_feature_rig(clip, &why);
    ASSERT_TRUE(matched) << file << ": " << why;
    // Left and right are told apart: no joint serves both sides.
    for (std::size_t r = 0; r < matched->size(); ++r)
      if ((*matched)[r].first.rfind("Left", 0) == 0)
        for (const auto& [rig, source] : *matched)
          if (rig == "Right" + (*matched)[r].first.substr(4)) {
            EXPECT_NE(source, (*matched)[r].second) << file << ": " << rig;
          }
  }
  std::cout << "matched " << files.size() << " of " << files.size() << " skeletons\n";
}

TEST(FilterBadOptions, ClearUsageErrors) {
  auto code_and_message = [](const std::function<void()>& f) { return error_of(f); };
  Error unknown_key = code_and_message([] { apply(cmu_walk(), "lowpass", {{"cutof", "6"}}); });
  EXPECT_EQ(unknown_key.code(), ErrorCode::usage);
  EXPECT_NE(unknown_key.message().find("unknown option 'cutof' for filter lowpass (known: cutoff, order)"), std::string::npos);
  Error nyquist = code_and_message([] { apply(cmu_walk(), "lowpass", {{"cutoff", "70"}}); });
  EXPECT_EQ(nyquist.code(), ErrorCode::usage);
  EXPECT_NE(nyquist.message().find("Nyquist frequency (60.000000 Hz)"), std::string::npos) << nyquist.message();
  Error beyond = code_and_message([] { apply(cmu_walk(), "trim", {{"end", "5000"}}); });
  EXPECT_NE(beyond.message().find("trim end 5000 is past the clip's 316 frames"), std::string::npos) << beyond.message();
  Error window = code_and_message([] { apply(cmu_walk(), "savgol", {{"window", "4"}}); });
  EXPECT_NE(window.message().find("window must be odd"), std::string::npos);
  Error unknown_filter = code_and_message([] { test::registry().filter("blur"); });
  EXPECT_NE(unknown_filter.message().find("no filter named 'blur' (known: "), std::string::npos);
}

// Key reduction (exporters' keys=reduce): the kept keys rebuild every joint within the
// tolerance at every frame (checked here by FK of the rebuilt motion, independently of the
// reduction's own check), a still pose needs its ends alone, and a tighter tolerance keeps
// more keys.
TEST(KeyReduction, KeepsEveryJointWithinTheToleranceAndNoMoreKeysThanNeeded) {
  const Clip clip = test::import_path(test::sample("09_06.bvh"));
  const int frames = clip.motion.frame_count();
  const std::vector<Vec3> exact = world_positions(clip);
  std::size_t previous = 0;
  for (double tolerance : {10.0, 1.0, 0.1}) {  // the clip's units (BVH: inches here)
    const KeyReduction keys = reduce_keys(clip.skeleton, clip.motion, tolerance);
    const std::vector<Vec3> rebuilt = world_positions(clip.skeleton, expand_keys(clip.motion, keys), 0, frames);
    double worst = 0;
    for (std::size_t i = 0; i < exact.size(); ++i) worst = std::max(worst, (rebuilt[i] - exact[i]).norm());
    EXPECT_LE(worst, tolerance);
    EXPECT_NEAR(worst, keys.max_error, 1e-9);
    for (const auto& k : keys.rotation_keys) {
      ASSERT_GE(k.size(), 2u);
      EXPECT_EQ(k.front(), 0);
      EXPECT_EQ(k.back(), frames - 1);
      EXPECT_TRUE(std::is_sorted(k.begin(), k.end()));
    }
    EXPECT_GT(keys.kept(), previous);  // tighter: more keys
    EXPECT_LT(keys.kept(), static_cast<std::size_t>(frames) * (clip.skeleton.size() + 1));
    previous = keys.kept();
  }
  Clip still = clip;
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < still.skeleton.size(); ++j) still.motion.rotation(f, j) = clip.motion.rotation(0, j);
  for (int f = 0; f < frames; ++f) still.motion.translation(f, 0) = clip.motion.translation(0, 0);
  const KeyReduction none = reduce_keys(still.skeleton, still.motion, 0.01);
  EXPECT_EQ(none.kept(), 2u * (still.skeleton.size() + 1));
  EXPECT_EQ(test::error_of([&] { reduce_keys(clip.skeleton, clip.motion, 0); }).code(), ErrorCode::usage);
  EXPECT_EQ(test::error_of([&] { reduce_keys(clip.skeleton, clip.motion, std::nan("")); }).code(), ErrorCode::usage);
}

}  // namespace
}  // namespace mtk
