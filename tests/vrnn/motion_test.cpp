// What makes generated motion look human, piece by piece: 6-D rotations and forward
// kinematics on the rig (rigid bones by construction), grounding, starts and priming,
// the split by clip, and the bundled default model against the bounds the issue sets.
#include "dataset.hpp"
#include "evaluation.hpp"
#include "generate.hpp"
#include "model_file.hpp"
#include "rotations.hpp"
#include "training.hpp"

#include <mtk/fk.hpp>

#include "test_support.hpp"

#include <Eigen/Geometry>

#include <set>
#include <sstream>

namespace mtk::vrnn {
namespace {

namespace fs = std::filesystem;

RigMotion rig_of(const std::string& sample) {
  CollectedDiagnostics d;
  return to_rig(test::import_path(test::sample(sample)), "auto");
}

Dataset sample_data() {
  CollectedDiagnostics d;
  return load_dataset(test::registry(), {test::sample("01_01.amc"), test::sample("07_01.amc"), test::sample("09_06.bvh")}, DataOptions{}, d,
                      nullptr);
}

RestOffsets sample_rest() {
  static const RestOffsets rest = rig_rest_offsets(sample_data());
  return rest;
}

TEST(VrnnRotations, SixDRoundTripIsExactAndAnyPairGivesARotation) {
  Random rng(3, 0, 0);
  for (int k = 0; k < 200; ++k) {
    const Vec3 axis = Vec3(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5).normalized();
    const Mat3 r = Eigen::AngleAxisd(6 * rng.uniform() - 3, axis).toRotationMatrix();
    double six[6];
    to_six_d(r, six);
    EXPECT_LT((from_six_d(six) - r).norm(), 1e-12);
    // A network's output is no exact pair of columns: Gram-Schmidt still gives a rotation.
    for (double& v : six) v += 0.3 * (rng.uniform() - 0.5);
    const Mat3 m = from_six_d(six);
    EXPECT_LT((m.transpose() * m - Mat3::Identity()).norm(), 1e-12);
    EXPECT_NEAR(m.determinant(), 1.0, 1e-12);
  }
  const double zero[6] = {0, 0, 0, 0, 0, 0};
  EXPECT_TRUE(from_six_d(zero).isApprox(Mat3::Identity()));
}

TEST(VrnnRotations, FeaturesOfTheRigsOwnMotionDecodeToTheSamePositions) {
  // Real motion fitted to the rig is motion the rig can do exactly: its rotation features
  // must give back its joint positions through forward kinematics.
  const RestOffsets rest = sample_rest();
  const RigMotion real = rig_of("01_01.amc");
  const PoseFit fit = fit_pose(rest, real.positions, real.frames());
  RigMotion rig;
  rig.positions = world_positions(fit.clip);
  const std::vector<double> features = rotation_features(rig, rest);
  ASSERT_EQ(features.size(), static_cast<std::size_t>(rig.frames()) * rotation_dims);
  const std::vector<BodyFrame> frames = body_frames(rig);
  const Clip decoded = clip_from_rotation_features(features.data(), rig.frames(), rest, frames[0]);
  const std::vector<Vec3> back = world_positions(decoded);
  double worst = 0;
  for (std::size_t i = 0; i < back.size(); ++i) worst = std::max(worst, (back[i] - rig.positions[i]).norm());
  EXPECT_LT(worst, 1e-6);  // micrometres over 1,000+ frames of integrated trajectory
  // And the bones of any decoded pose are the rig's, whatever the features say.
  std::vector<double> noisy = features;
  Random rng(5, 0, 0);
  for (double& v : noisy) v += 0.2 * (rng.uniform() - 0.5);
  const auto [mean, max] = bone_length_error(rest, world_positions(clip_from_rotation_features(noisy.data(), 100, rest, start_frame())));
  EXPECT_LT(max, 1e-9);
  EXPECT_EQ(feature_names(FeatureKind::rotations).size(), static_cast<std::size_t>(rotation_dims));
}

// The rig standing still (legs straight down), its hips at `height`.
Clip standing(const RestOffsets& rest, int frames, double height) {
  Clip clip;
  clip.skeleton = rig_skeleton(rest);
  clip.motion = Motion(frames, rig_joints, feature_fps, {hips});
  for (int f = 0; f < frames; ++f) clip.motion.translation(f, 0) = Vec3(0, height, 0);
  return clip;
}

double lowest_foot(const Clip& clip, int frame) {
  const std::vector<Vec3> p = world_positions(clip.skeleton, clip.motion, frame, frame + 1);
  double low = 1e9;
  for (int j : foot_joints) low = std::min(low, p[static_cast<std::size_t>(j)].y());
  return low;
}

TEST(VrnnGrounding, FloatingAndSunkenFeetAreBroughtToTheFloorAndAJumpKeepsItsArc) {
  const RestOffsets rest = sample_rest();
  Clip up = standing(rest, 60, 1.4), down = standing(rest, 60, 0.5);
  ground_feet(up);
  ground_feet(down);
  for (int f = 0; f < 60; ++f) {
    EXPECT_NEAR(lowest_foot(up, f), 0.0, 1e-6) << f;
    EXPECT_NEAR(lowest_foot(down, f), 0.0, 1e-6) << f;
  }
  // A jump: standing, 0.4 s in the air up to 30 cm, standing again. The contacts are put on
  // the floor; the flight keeps its height above them.
  Clip jump = standing(rest, 90, 1.2);
  for (int f = 40; f < 52; ++f) jump.motion.translation(f, 0).y() += 0.3 * std::sin(3.14159265 * (f - 39) / 13.0);
  const double stand = lowest_foot(jump, 0);
  ground_feet(jump);
  EXPECT_NEAR(lowest_foot(jump, 10), 0.0, 1e-6);
  EXPECT_NEAR(lowest_foot(jump, 80), 0.0, 1e-6);
  EXPECT_GT(lowest_foot(jump, 46), 0.2);
  EXPECT_GT(stand, 0.1);  // the clip did float before
  for (int f = 0; f < 90; ++f) EXPECT_GE(lowest_foot(jump, f), -1e-9);
}

TEST(VrnnGrounding, ABodyHoveringForTwoSecondsIsBroughtDown) {
  // Generated motion can rise and glide with its feet moving for longer than any flight:
  // 2 s at 40 cm above its stance, gliding 1.5 m/s. A jump keeps its arc (above); this
  // comes down to the floor, and no foot goes below it.
  const RestOffsets rest = sample_rest();
  Clip hover = standing(rest, 120, 1.2);
  for (int f = 30; f < 90; ++f) hover.motion.translation(f, 0) += Vec3(0.05 * (f - 30), 0.4, 0);
  for (int f = 90; f < 120; ++f) hover.motion.translation(f, 0).x() += 3.0;
  ground_feet(hover);
  // The 3 Hz low-pass of the shift leaks micrometres below the floor; the smooth raise
  // that takes them back lifts the neighbouring frames by as little.
  EXPECT_NEAR(lowest_foot(hover, 10), 0.0, 1e-3);
  EXPECT_NEAR(lowest_foot(hover, 110), 0.0, 1e-3);
  for (int f = 45; f < 75; ++f) EXPECT_LT(lowest_foot(hover, f), 0.05) << f;
  for (int f = 0; f < 120; ++f) EXPECT_GE(lowest_foot(hover, f), -1e-9) << f;
}

TEST(VrnnGrounding, ASlidingPlantedFootIsHeldStillWithRigidBones) {
  // Knees bent, the body gliding forward 0.18 m/s over the floor with its feet on
  // it: after lock_feet the feet stay put in the middle of the contact, the bones keep
  // their lengths, and the knees still bend forward.
  const RestOffsets rest = sample_rest();
  Clip clip = standing(rest, 40, 1.0);
  for (int f = 0; f < 40; ++f) {
    clip.motion.translation(f, 0).z() += 0.006 * f;
    for (int j : {left_up_leg, right_up_leg}) clip.motion.rotation(f, j) = Quat(Eigen::AngleAxisd(-0.5, Vec3::UnitX()));
    for (int j : {left_leg, right_leg}) clip.motion.rotation(f, j) = Quat(Eigen::AngleAxisd(1.0, Vec3::UnitX()));
  }
  ground_feet(clip);
  const std::vector<Vec3> before = world_positions(clip);
  lock_feet(clip);
  const std::vector<Vec3> after = world_positions(clip);
  auto at = [](const std::vector<Vec3>& p, int f, int j) {
    return p[static_cast<std::size_t>(f) * rig_joints + static_cast<std::size_t>(j)];
  };
  for (int j : foot_joints) {
    EXPECT_GT((at(before, 30, j) - at(before, 10, j)).norm(), 0.1) << j;  // it slid
    EXPECT_LT((at(after, 30, j) - at(after, 10, j)).norm(), 0.005) << j;  // now it stands
  }
  EXPECT_LT(bone_length_error(rest, after).second, 1e-9);
  for (int f = 0; f < 40; ++f)
    for (int leg : {left_leg, right_leg}) {
      const Vec3 knee = at(after, f, leg), hip = at(after, f, rig_parents[static_cast<std::size_t>(leg)]);
      const Vec3 ankle = at(after, f, leg + 1);
      EXPECT_GT(knee.z() - (hip.z() + ankle.z()) / 2, 0.0) << f;  // the knee in front of the hip-ankle line
    }
}

TEST(VrnnGrounding, APlantedFootThatJerksForTwoFramesStaysWhereItStands) {
  // Generated feet on the floor often speed past the contact threshold for a frame or
  // two. The body glides as above, and for two frames lurches 7 cm a frame (2.3 m/s): the
  // feet are held through the lurch by one lock, not released and re-planted on the floor.
  const RestOffsets rest = sample_rest();
  Clip clip = standing(rest, 40, 1.0);
  double z = 0;
  for (int f = 0; f < 40; ++f) {
    z += f == 18 || f == 19 ? 0.07 : 0.006;
    clip.motion.translation(f, 0).z() += z;
    for (int j : {left_up_leg, right_up_leg}) clip.motion.rotation(f, j) = Quat(Eigen::AngleAxisd(-0.5, Vec3::UnitX()));
    for (int j : {left_leg, right_leg}) clip.motion.rotation(f, j) = Quat(Eigen::AngleAxisd(1.0, Vec3::UnitX()));
  }
  ground_feet(clip);
  lock_feet(clip);
  const std::vector<Vec3> after = world_positions(clip);
  auto at = [&](int f, int j) { return after[static_cast<std::size_t>(f) * rig_joints + static_cast<std::size_t>(j)]; };
  for (int j : foot_joints)
    for (int f = 5; f < 35; ++f) EXPECT_LT((at(f, j) - at(5, j)).norm(), 0.005) << j << " " << f;
  EXPECT_LT(bone_length_error(rest, after).second, 1e-9);
}

TEST(VrnnContacts, RealLabelsAlternateFeetInAWalkAndLeaveTheGroundInAJump) {
  // The contact columns a model learns: in CMU 07_01's walk each foot is planted for about
  // the stance share of a gait cycle and some foot nearly always is; in 01_01's forward
  // jumps both feet leave the ground together.
  auto shares = [](const RigMotion& rig) {
    const std::vector<double> labels = foot_contact_labels(rig.positions);
    EXPECT_EQ(labels.size(), static_cast<std::size_t>(rig.frames()) * contact_columns);
    std::array<double, 3> out{};  // left planted, right planted, neither
    for (int f = 0; f < rig.frames(); ++f) {
      const double l = labels[static_cast<std::size_t>(2 * f)], r = labels[static_cast<std::size_t>(2 * f + 1)];
      EXPECT_TRUE((l == 0 || l == 1) && (r == 0 || r == 1));
      out[0] += l / rig.frames(), out[1] += r / rig.frames(), out[2] += (l == 0 && r == 0) / static_cast<double>(rig.frames());
    }
    return out;
  };
  const auto walk = shares(rig_of("07_01.amc")), jump = shares(rig_of("01_01.amc"));
  for (int k = 0; k < 2; ++k) {
    EXPECT_GT(walk[static_cast<std::size_t>(k)], 0.45);
    EXPECT_LT(walk[static_cast<std::size_t>(k)], 0.85);
  }
  EXPECT_LT(walk[2], 0.1);
  EXPECT_GT(jump[2], 0.1);
  // Appended after the rotations, frame by frame.
  const RigMotion rig = rig_of("07_01.amc");
  const std::vector<double> rotations = rotation_features(rig, sample_rest());
  const std::vector<double> both = with_contact_columns(rotations, rotation_dims, rig.positions);
  ASSERT_EQ(both.size(), static_cast<std::size_t>(rig.frames()) * (rotation_dims + contact_columns));
  const std::vector<double> labels = foot_contact_labels(rig.positions);
  for (int f : {0, 57, rig.frames() - 1}) {
    const std::size_t row = static_cast<std::size_t>(f) * (rotation_dims + contact_columns);
    EXPECT_EQ(both[row + 5], rotations[static_cast<std::size_t>(f) * rotation_dims + 5]);
    EXPECT_EQ(both[row + rotation_dims + 1], labels[static_cast<std::size_t>(2 * f + 1)]);
  }
  EXPECT_EQ(feature_names(FeatureKind::rotations, true).back(), "right_foot_contact");
}

TEST(VrnnGrounding, AFootThePredictionPlantsStandsOnTheFloorAndTheSwingingOneIsFree) {
  // The body glides 2.4 m/s, faster than a foot the heights and speeds alone would hold,
  // the left foot 6 cm above the floor, the right leg lifted (hip and knee bent, its foot
  // in the air). The model plants the left foot for frames 10-29: it comes down to the
  // floor and stands still there, though it hovered and slid; the right leg, in the air
  // and never planted, is not locked.
  const RestOffsets rest = sample_rest();
  Clip clip = standing(rest, 40, 1.0);
  for (int f = 0; f < 40; ++f) {
    clip.motion.translation(f, 0).z() += 0.08 * f;
    clip.motion.rotation(f, left_up_leg) = Quat(Eigen::AngleAxisd(-0.5, Vec3::UnitX()));
    clip.motion.rotation(f, left_leg) = Quat(Eigen::AngleAxisd(1.0, Vec3::UnitX()));
    clip.motion.rotation(f, right_up_leg) = Quat(Eigen::AngleAxisd(-1.2, Vec3::UnitX()));
    clip.motion.rotation(f, right_leg) = Quat(Eigen::AngleAxisd(1.2, Vec3::UnitX()));
  }
  const double hover = 0.06 - lowest_foot(clip, 0);
  for (int f = 0; f < 40; ++f) clip.motion.translation(f, 0).y() += hover;
  ASSERT_NEAR(lowest_foot(clip, 20), 0.06, 1e-9);
  PlantedFeet planted{std::vector<unsigned char>(40, 0), std::vector<unsigned char>(40, 0)};
  for (int f = 10; f < 30; ++f) planted[0][static_cast<std::size_t>(f)] = 1;
  WorldPoses poses = world_poses(clip);
  ground_feet(clip, 0, poses, &planted);
  anchor_root(clip, 0, poses, &planted);
  const Clip unlocked = clip;
  lock_feet(clip, 0, poses, &planted);
  const std::vector<Vec3> after = world_positions(clip);
  auto at = [&](int f, int j) { return after[static_cast<std::size_t>(f) * rig_joints + static_cast<std::size_t>(j)]; };
  for (int f = 10; f < 30; ++f) {
    for (int j : {left_foot, left_toe}) EXPECT_LT((at(f, j) - at(10, j)).norm(), 0.005) << f;
    EXPECT_LT(std::min(at(f, left_foot).y(), at(f, left_toe).y()), 0.01) << f;  // on the floor
    EXPECT_GE(std::min(at(f, left_foot).y(), at(f, left_toe).y()), -1e-9) << f;
    EXPECT_GT(std::min(at(f, right_foot).y(), at(f, right_toe).y()), 0.15) << f;  // in the air
  }
  for (int f = 0; f < 40; ++f)
    for (int j : {right_up_leg, right_leg, right_foot})
      EXPECT_EQ(clip.motion.rotation(f, j).coeffs(), unlocked.motion.rotation(f, j).coeffs()) << f;
  EXPECT_NE(clip.motion.rotation(20, left_leg).coeffs(), unlocked.motion.rotation(20, left_leg).coeffs());
  EXPECT_LT(bone_length_error(rest, after).second, 1e-9);
}

TEST(VrnnGrounding, ABodyGlidingOverPlantedFeetIsBroughtBackOverThem) {
  // Standing with the feet on the floor while the whole body glides 0.24 m/s sideways:
  // anchor_root takes the glide out of the root (the feet stop sliding) once the 3 Hz
  // correction has settled, and leaves the height and the pose alone.
  const RestOffsets rest = sample_rest();
  Clip clip = standing(rest, 60, 1.0);
  for (int f = 0; f < 60; ++f) clip.motion.translation(f, 0).x() += 0.008 * f;
  ground_feet(clip);
  const Clip before = clip;
  anchor_root(clip);
  auto toe = [](const Clip& c, int f) { return world_positions(c.skeleton, c.motion, f, f + 1)[static_cast<std::size_t>(left_toe)]; };
  EXPECT_GT((toe(before, 45) - toe(before, 15)).norm(), 0.2);  // it slid 24 cm
  EXPECT_LT((toe(clip, 45) - toe(clip, 15)).norm(), 0.01);     // now it stands
  for (int f = 0; f < 60; ++f) {
    EXPECT_DOUBLE_EQ(clip.motion.translation(f, 0).y(), before.motion.translation(f, 0).y()) << f;
    for (int j = 0; j < rig_joints; ++j) EXPECT_EQ(clip.motion.rotation(f, j).coeffs(), before.motion.rotation(f, j).coeffs());
  }
  // A body walking in the air (no contact) is left where it is.
  Clip flying = standing(rest, 30, 1.6);
  for (int f = 0; f < 30; ++f) flying.motion.translation(f, 0).x() += 0.05 * f;
  const Clip flown = flying;
  anchor_root(flying);
  for (int f = 0; f < 30; ++f) EXPECT_EQ(flying.motion.translation(f, 0), flown.motion.translation(f, 0)) << f;
}

TEST(VrnnData, TheSplitKeepsWholeTrialsApartWithTheirMirrorImagesAndConversions) {
  // Twelve CMU trials (copies of two sample clips under other trial names), and a second
  // "conversion" of three of them in another folder: each trial's windows, its mirror
  // image's and its other conversion's, are in one split only.
  const fs::path dir = test::temp_dir() / "split";
  for (int i = 0; i < 12; ++i) {
    const bool walk = i % 2;
    const fs::path sub = dir / (walk ? "07" : "01");
    fs::create_directories(sub);
    const std::string name = (walk ? "07_" : "01_") + std::string(i < 10 ? "0" : "") + std::to_string(i) + ".amc";
    fs::copy_file(test::sample(walk ? "07_01.amc" : "01_01.amc"), sub / name);
    if (!fs::exists(sub / (walk ? "07.asf" : "01.asf")))
      fs::copy_file(test::sample(walk ? "07.asf" : "01.asf"), sub / (walk ? "07.asf" : "01.asf"));
    if (i < 3) {
      fs::create_directories(dir / "conversion" / (walk ? "07" : "01"));
      fs::copy_file(sub / name, dir / "conversion" / (walk ? "07" : "01") / name);
      if (!fs::exists(dir / "conversion" / (walk ? "07" : "01") / (walk ? "07.asf" : "01.asf")))
        fs::copy_file(sub / (walk ? "07.asf" : "01.asf"), dir / "conversion" / (walk ? "07" : "01") / (walk ? "07.asf" : "01.asf"));
    }
  }
  DataOptions options;
  options.mirror = true;
  options.window = 64;
  options.hop = 16;
  CollectedDiagnostics d;
  const Dataset data = load_dataset(test::registry(), {dir}, options, d, nullptr);
  ASSERT_EQ(data.clips.size(), 30u);
  std::map<std::string, std::set<int>> splits;  // trial -> which splits hold its windows
  const std::vector<Dataset::Window>* sets[] = {&data.train, &data.validation, &data.test};
  for (int s = 0; s < 3; ++s)
    for (const auto& w : *sets[s]) splits[fs::path(data.clips[static_cast<std::size_t>(w.clip)].source).filename().string()].insert(s);
  ASSERT_EQ(splits.size(), 12u);
  for (const auto& [trial, in] : splits) EXPECT_EQ(in.size(), 1u) << trial;
  EXPECT_FALSE(data.test.empty());
  EXPECT_FALSE(data.validation.empty());
  // A model's stored test list is honoured wherever the data folder now is.
  DataOptions again = options;
  again.test_sources = data.sources(data.test);
  for (auto& s : again.test_sources)
    s = "/elsewhere/data/" + fs::path(s).parent_path().filename().string() + "/" + fs::path(s).filename().string();
  const Dataset reloaded = load_dataset(test::registry(), {dir}, again, d, nullptr);
  EXPECT_EQ(reloaded.sources(reloaded.test), data.sources(data.test));
  again.test_sources = {"/nowhere/x/y.amc"};
  EXPECT_THROW(load_dataset(test::registry(), {dir}, again, d, nullptr), Error);
}

// A small rotation model trained on the samples, for the generation tests.
const Model& small_rotation_model() {
  static const Model model = [] {
    Dataset data = sample_data();
    use_rotation_features(data, rig_rest_offsets(data));
    TrainingOptions t;
    t.kind = FeatureKind::rotations;
    t.epochs = 3;
    t.batch = 4;
    t.tile = 2;
    t.checkpoint_every = 0;
    std::ostringstream progress;
    Model m = train(data, t, progress, false);
    pick_starts(data, m, 40, 8, 1);
    return m;
  }();
  return model;
}

TEST(VrnnGeneration, SequencesStartFromDifferentRealPoses) {
  const Model& model = small_rotation_model();
  ASSERT_EQ(model.start_count(), 40);
  std::set<int> starts;
  for (int i = 0; i < 36; ++i) starts.insert(start_of(model, 7, i));
  EXPECT_EQ(starts.size(), 36u);  // 36 sequences, 36 of the 40 snippets
  const Eigen::MatrixXd f = generate_features(model, 36, 16, 7);
  std::set<std::vector<double>> first_rows;
  for (int i = 0; i < 36; ++i) first_rows.insert(std::vector<double>(f.row(i).data(), f.row(i).data() + rotation_dims));
  EXPECT_EQ(first_rows.size(), 36u);
  // Round trip of the model file keeps the starts.
  const Model back = decode_model(encode_model(model), "memory");
  EXPECT_EQ(back.starts, model.starts);
  EXPECT_EQ(back.start_frames, 8);
  EXPECT_EQ(back.kind, FeatureKind::rotations);
}

TEST(VrnnCli, PrimingKeepsTheClipAndContinuesIt) {
  const fs::path dir = test::temp_dir();
  const fs::path model = dir / "small.vrnn";
  save_model(small_rotation_model(), model);
  const auto r = test::run_mtk({"synth", "vrnn", "--model", model.string(), "--prime", test::sample("01_01.amc").string(), "--frames", "30",
                                "-o", (dir / "go.bvh").string(), "--opt", "ground=false"});
  ASSERT_EQ(r.status, 0) << r.err;
  const Clip out = test::import_path(dir / "go.bvh");
  const RigMotion prime = rig_of("01_01.amc");
  ASSERT_EQ(out.motion.frame_count(), prime.frames() + 30);
  // The kept frames are the clip on the rig: the rig's pose fit of it, in its own place.
  const PoseFit fit = fit_pose(small_rotation_model().rest_offsets, prime.positions, prime.frames());
  const std::vector<Vec3> expected = world_positions(fit.clip);
  const std::vector<Vec3> got = world_positions(out.skeleton, out.motion, 0, prime.frames());
  double worst = 0;
  for (std::size_t i = 0; i < got.size(); ++i) worst = std::max(worst, (got[i] - expected[i]).norm());
  EXPECT_LT(worst, 1e-3);  // BVH text keeps six decimals
  // The continuation starts where the clip ends (no jump of the root).
  const Vec3 last = out.motion.translation(prime.frames() - 1, 0), next = out.motion.translation(prime.frames(), 0);
  EXPECT_LT((next - last).norm(), 0.2);
  // Dropping the primed frames leaves the 30 generated ones.
  const auto dropped = test::run_mtk({"synth", "vrnn", "--model", model.string(), "--prime", test::sample("01_01.amc").string(), "--frames",
                                      "30", "-o", (dir / "only.bvh").string(), "--opt", "keep_prime=false"});
  ASSERT_EQ(dropped.status, 0) << dropped.err;
  EXPECT_EQ(test::import_path(dir / "only.bvh").motion.frame_count(), 30);
}

TEST(VrnnBundled, TheDefaultModelKeepsBonesAndFeetOnTheFloor) {
  // 8 sequences of the default model, as `mtk synth vrnn` writes them: rigid bones, no foot
  // below the floor, floating in at most half the frames (the model card gives the held-out
  // figures; the paper-style model this replaced floated in 0.83 more frames than real
  // motion), and all starting from different poses.
  const Model model = bundled_model("cmu");
  ASSERT_EQ(model.kind, FeatureKind::rotations);
  const Eigen::MatrixXd f = generate_features(model, 8, 128, 3, {}, 0, model.record.value("temperature", 1.0));
  DecodeOptions decode;
  decode.smooth_hz = model.record.value("smooth_hz", 0.0);
  std::vector<MeasuredWindow> windows;
  std::vector<Eigen::MatrixXd> none;
  std::set<int> starts;
  for (int i = 0; i < 8; ++i) {
    const Eigen::RowVectorXd row = f.row(i);
    const Decoded d = decode_features(model, row.data(), 128, start_frame(), decode);
    EXPECT_LT(d.bone_max, 1e-9);
    EXPECT_EQ(d.fit_max, 0.0);
    windows.push_back({world_positions(d.clip), 0.0});  // generated motion stands on y = 0
    none.push_back(Eigen::MatrixXd::Zero(128, 1));
    starts.insert(start_of(model, 3, i));
  }
  EXPECT_EQ(starts.size(), 8u);
  const MotionStatistics s = motion_statistics(windows, none, 128);
  EXPECT_LE(s.floating, 0.5);
  EXPECT_LE(s.penetration, 0.01);
  EXPECT_GT(s.speed, 0.2);  // it moves
  EXPECT_LT(s.speed, 3.0);  // and does not explode
  // The paper's model, decoded the same way, does not keep its bones.
  const Model paper = bundled_model("paper");
  const Eigen::MatrixXd g = generate_features(paper, 1, 128, 3);
  const Eigen::RowVectorXd row = g.row(0);
  EXPECT_GT(decode_features(paper, row.data(), 128, start_frame(), DecodeOptions{}).bone_mean, 0.01);
}

TEST(VrnnBundled, FootLocksEaseInAndOutWithoutASuddenStep) {
  // The lock moves a planted foot to where it stands; easing in and out, that correction
  // must never move the foot faster from one frame to the next than real feet ever move
  // (the fastest foot joint of CMU 01_01 and 07_01, the jump and the walk).
  double real_fastest = 0;
  for (const char* name : {"01_01.amc", "07_01.amc"}) {
    const RigMotion real = rig_of(name);
    for (int f = 1; f < real.frames(); ++f)
      for (int j : foot_joints) real_fastest = std::max(real_fastest, (real.at(f, j) - real.at(f - 1, j)).norm() * feature_fps);
  }
  ASSERT_GT(real_fastest, 2.0);  // a walk's swing foot
  const Model model = bundled_model("cmu");
  const Eigen::MatrixXd features = generate_features(model, 8, 128, 3, {}, 0, model.record.value("temperature", 1.0));
  DecodeOptions unlocked;
  unlocked.smooth_hz = model.record.value("smooth_hz", 0.0);
  unlocked.ground = false;
  double largest_step = 0, largest_correction = 0;
  for (int i = 0; i < 8; ++i) {
    const Eigen::RowVectorXd row = features.row(i);
    Decoded d = decode_features(model, row.data(), 128, start_frame(), unlocked);
    Clip& clip = d.clip;
    // As synth does: the feet the model plants, when it predicts contacts.
    const PlantedFeet* planted = model.contacts ? &d.planted : nullptr;
    WorldPoses poses = world_poses(clip);
    ground_feet(clip, 0, poses, planted);
    anchor_root(clip, 0, poses, planted);
    const std::vector<Vec3> before = world_positions(clip);
    lock_feet(clip, 0, poses, planted);
    const std::vector<Vec3> after = world_positions(clip);
    auto correction = [&](int f, int j) {
      const std::size_t at = static_cast<std::size_t>(f) * rig_joints + static_cast<std::size_t>(j);
      return Vec3(after[at] - before[at]);
    };
    for (int f = 1; f < 128; ++f)
      for (int j : foot_joints) {
        largest_correction = std::max(largest_correction, correction(f, j).norm());
        largest_step = std::max(largest_step, (correction(f, j) - correction(f - 1, j)).norm() * feature_fps);
      }
  }
  EXPECT_GT(largest_correction, 0.01);  // the locks did hold feet somewhere
  EXPECT_LT(largest_step, real_fastest) << "real feet move at most " << real_fastest << " m/s";
}

}  // namespace
}  // namespace mtk::vrnn
