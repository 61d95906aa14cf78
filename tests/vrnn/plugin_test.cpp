// The VRNN plugin end to end: features and their inverse on real clips, the model file and
// its failure modes, training (determinism, resume, overfitting), generation to clips, and
// the command line's errors.
#include "controls.hpp"
#include "dataset.hpp"
#include "features.hpp"
#include "generate.hpp"
#include "model_file.hpp"
#include "steer.hpp"
#include "training.hpp"

#include "model/batch.hpp"

#include <mtk/fk.hpp>

#include "test_support.hpp"

#include <cmath>
#include <cstring>
#include <sstream>

namespace mtk::vrnn {
namespace {

using test::error_of;
namespace fs = std::filesystem;

RigMotion rig_of(const std::string& sample, const std::string& map = "auto") {
  CollectedDiagnostics d;
  return to_rig(test::import_path(test::sample(sample)), map);
}

// Worst distance between the input positions and those rebuilt from the features, over
// 128-frame windows (each started from its own first body frame).
double worst_round_trip(const RigMotion& rig, int window = 128) {
  const std::vector<double> features = compute_features(rig);
  const std::vector<BodyFrame> frames = body_frames(rig);
  double worst = 0;
  for (int first = 0; first + window <= rig.frames(); first += 64) {
    const std::vector<Vec3> rebuilt =
        positions_from_features(&features[static_cast<std::size_t>(first) * feature_dims], window, frames[static_cast<std::size_t>(first)]);
    for (int f = 0; f < window; ++f)
      for (int j = 0; j < rig_joints; ++j)
        worst = std::max(worst,
                         (rebuilt[static_cast<std::size_t>(f) * rig_joints + static_cast<std::size_t>(j)] - rig.at(first + f, j)).norm());
  }
  return worst;
}

TEST(VrnnFeatures, FiftyEightNamedColumnsZeroVelocityFirst) {
  const auto names = feature_names();
  ASSERT_EQ(names.size(), 58u);
  EXPECT_EQ(names.front(), "root_y");
  EXPECT_EQ(names[1], "LeftUpLeg.x");
  EXPECT_EQ(names[54], "RightHand.z");
  EXPECT_EQ(names[57], "root_wy");
  const RigMotion rig = rig_of("01_01.amc");
  const std::vector<double> f = compute_features(rig);
  EXPECT_EQ(f[feature_vx], 0.0);
  EXPECT_EQ(f[feature_vz], 0.0);
  EXPECT_EQ(f[feature_wy], 0.0);
  // 30 fps, metres: the CMU subject's hips stand about a metre above the floor.
  EXPECT_GT(f[0], 0.7);
  EXPECT_LT(f[0], 1.2);
}

TEST(VrnnFeatures, BodyFrameIsLeftHandedAndItsInverseExact) {
  const RigMotion rig = rig_of("07_01.amc");
  for (const BodyFrame& b : body_frames(rig)) {
    EXPECT_NEAR(b.rotation.determinant(), -1.0, 1e-12);
    EXPECT_LT((b.rotation.transpose() * b.rotation - Mat3::Identity()).norm(), 1e-12);
    EXPECT_EQ(b.rotation.col(1), Vec3(0, 1, 0));
  }
}

TEST(VrnnFeatures, RoundTripWithinAMillimetreOnCmuClips) {
  // 07_01 and 09_06 are shorter than 128 frames at 30 fps: shorter windows there.
  for (const auto& [sample, window] : {std::pair{"01_01.amc", 128}, std::pair{"07_01.amc", 64}, std::pair{"09_06.bvh", 32}}) {
    const RigMotion rig = rig_of(sample);
    ASSERT_GE(rig.frames(), window) << sample;
    EXPECT_LT(worst_round_trip(rig, window), 1e-3) << sample;
  }
}

TEST(VrnnFeatures, RoundTripOnTheSharedCorpus) {
  auto data = test::shared_data();
  if (!data) GTEST_SKIP() << "../shared/data absent";
  int checked = 0;
  for (const auto& file : test::files_with_extension(*data / "cmu-bvh" / "cgspeed-daz", {"bvh"})) {
    CollectedDiagnostics d;
    const RigMotion rig = to_rig(test::import_path(file), "auto");
    if (rig.frames() < 128) continue;
    EXPECT_LT(worst_round_trip(rig), 1e-3) << file;
    if (++checked == 12) break;
  }
  EXPECT_GT(checked, 5);
}

TEST(VrnnFeatures, EveryCmuBvhConversionFitsAPreset) {
  auto data = test::shared_data();
  if (!data) GTEST_SKIP() << "../shared/data absent";
  const auto files = test::files_with_extension(*data / "cmu-bvh", {"bvh"});
  ASSERT_FALSE(files.empty());
  for (const auto& file : files) {
    CollectedDiagnostics d;
    EXPECT_NO_THROW(to_rig(test::import_path(file), "auto")) << file;
  }
}

TEST(VrnnFeatures, UnmappedJointsAreNamed) {
  const fs::path dir = test::temp_dir();
  test::write_file(dir / "partial.map", "Hips root\nLeftUpLeg lfemur\n");
  CollectedDiagnostics d;
  Error e = error_of([&] { to_rig(test::import_path(test::sample("01_01.amc")), (dir / "partial.map").string()); });
  EXPECT_NE(std::string(e.what()).find("LeftLeg"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("RightHand"), std::string::npos) << e.what();
}

// A small model trained on the repo's CMU samples, shared by the tests below.
Dataset sample_data() {
  CollectedDiagnostics d;
  return load_dataset(test::registry(), {test::sample("01_01.amc"), test::sample("07_01.amc"), test::sample("09_06.bvh")}, DataOptions{}, d,
                      nullptr);
}

TrainingOptions quick_options(int epochs, int threads) {
  TrainingOptions t;
  t.epochs = epochs;
  t.batch = 4;
  t.threads = threads;
  t.tile = 2;
  t.checkpoint_every = 0;
  return t;
}

const Model& small_model() {
  static const Model model = [] {
    std::ostringstream progress;
    return train(sample_data(), quick_options(4, 1), progress, false);
  }();
  return model;
}

TEST(VrnnModelFile, RoundTripIsExact) {
  const Model& m = small_model();
  const std::string bytes = encode_model(m);
  EXPECT_LT(bytes.size(), 1u << 20);
  const Model back = decode_model(bytes, "m.vrnn");
  ASSERT_EQ(back.params.size(), m.params.size());
  EXPECT_EQ(std::memcmp(back.params.data(), m.params.data(), m.params.size() * sizeof(float)), 0);
  EXPECT_EQ(back.mean, m.mean);
  EXPECT_EQ(back.stdev, m.stdev);
  EXPECT_EQ(back.config.dims.h, 32);
  EXPECT_EQ(encode_model(back), bytes);
}

TEST(VrnnModelFile, AModelWithContactColumnsKeepsThemAndOnlyRotationModelsMayHaveThem) {
  Dataset data = sample_data();
  use_rotation_features(data, rig_rest_offsets(data), true);
  TrainingOptions options = quick_options(1, 1);
  options.kind = FeatureKind::rotations;
  std::ostringstream progress;
  const Model m = train(data, options, progress, false);
  EXPECT_TRUE(m.contacts);
  EXPECT_EQ(m.config.dims.x, rotation_dims + contact_columns);
  const Model back = decode_model(encode_model(m), "c.vrnn");
  EXPECT_TRUE(back.contacts);
  EXPECT_EQ(back.config.dims.x, rotation_dims + contact_columns);
  Model forged = small_model();  // positions
  forged.contacts = true;
  EXPECT_NE(std::string(error_of([&] { decode_model(encode_model(forged), "f.vrnn"); }).what()).find("contact"), std::string::npos);
}

TEST(VrnnModelFile, TruncatedCorruptedWrongVersionAndForeignFilesAreRefused) {
  const std::string bytes = encode_model(small_model());
  auto message = [](const std::string& b) { return std::string(error_of([&] { decode_model(b, "bad.vrnn"); }).what()); };
  EXPECT_NE(message(bytes.substr(0, bytes.size() / 2)).find("truncated"), std::string::npos);
  EXPECT_NE(message(bytes.substr(0, 10)).find("bad.vrnn"), std::string::npos);
  std::string corrupt = bytes;
  corrupt[corrupt.size() - 100] ^= 0x40;
  EXPECT_NE(message(corrupt).find("checksum"), std::string::npos);
  std::string version = bytes;
  version[8] = 9;
  EXPECT_NE(message(version).find("version 9"), std::string::npos);
  EXPECT_NE(message("BVH HIERARCHY ROOT Hips {}").find("not an mtk VRNN model"), std::string::npos);
  EXPECT_NE(message("").find("too short"), std::string::npos);
}

TEST(VrnnTraining, SameSeedSameModelWhateverTheThreadCount) {
  const Dataset data = sample_data();
  std::ostringstream progress;
  const Model one = train(data, quick_options(2, 1), progress, false);
  const Model two = train(data, quick_options(2, 2), progress, false);
  ASSERT_EQ(one.params.size(), two.params.size());
  EXPECT_EQ(std::memcmp(one.params.data(), two.params.data(), one.params.size() * sizeof(float)), 0);
  TrainingOptions other = quick_options(2, 1);
  other.seed = 2;
  const Model three = train(data, other, progress, false);
  EXPECT_NE(std::memcmp(one.params.data(), three.params.data(), one.params.size() * sizeof(float)), 0);
}

TEST(VrnnTraining, ResumingACheckpointGivesTheUninterruptedModel) {
  const Dataset data = sample_data();
  const fs::path dir = test::temp_dir();
  std::ostringstream progress;
  TrainingOptions straight = quick_options(4, 1);
  const Model whole = train(data, straight, progress, false);
  TrainingOptions first = quick_options(2, 1);
  first.checkpoint = dir / "run.ckpt";
  first.log = dir / "run.csv";
  train(data, first, progress, false);
  TrainingOptions second = quick_options(4, 1);
  second.resume = dir / "run.ckpt";
  second.log = dir / "run.csv";
  const Model resumed = train(data, second, progress, false);
  EXPECT_EQ(std::memcmp(whole.params.data(), resumed.params.data(), whole.params.size() * sizeof(float)), 0);
  // The log holds a header and one line per epoch across both runs.
  const std::string log = test::read_file(dir / "run.csv");
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 5);
}

TEST(VrnnTraining, WeightAveragingKeepsTheMeanOfTheLastEpochsAndSurvivesAResume) {
  const Dataset data = sample_data();
  const fs::path dir = test::temp_dir();
  std::ostringstream progress;
  // The parameters at the end of epochs 2, 3 and 4, each from an uninterrupted run.
  std::vector<Model> ends;
  for (int epochs = 2; epochs <= 4; ++epochs) {
    TrainingOptions t = quick_options(epochs, 1);
    t.keep_last = true;
    ends.push_back(train(data, t, progress, false));
  }
  TrainingOptions averaged = quick_options(4, 1);
  averaged.average_from = 2;
  const Model mean = train(data, averaged, progress, false);
  ASSERT_EQ(mean.params.size(), ends[0].params.size());
  double largest_step = 0, largest_error = 0;
  for (std::size_t k = 0; k < mean.params.size(); ++k) {
    const double expected = (static_cast<double>(ends[0].params[k]) + ends[1].params[k] + ends[2].params[k]) / 3;
    largest_error = std::max(largest_error, std::abs(mean.params[k] - expected));
    largest_step = std::max(largest_step, static_cast<double>(std::abs(ends[2].params[k] - ends[0].params[k])));
  }
  EXPECT_LT(largest_error, 1e-6);
  EXPECT_GT(largest_step, 1e-4);  // the epochs moved the parameters, so the mean is not any one of them
  EXPECT_EQ(mean.record.at("kept").get<std::string>(), "average of the last 3 epochs");

  // Interrupted after epoch 3 and resumed, the average carries on from the checkpoint.
  TrainingOptions first = quick_options(3, 1);
  first.average_from = 2;
  first.checkpoint = dir / "run.ckpt";
  first.log = dir / "run.csv";
  train(data, first, progress, false);
  TrainingOptions second = quick_options(4, 1);
  second.average_from = 2;
  second.resume = dir / "run.ckpt";
  second.log = dir / "run.csv";
  const Model resumed = train(data, second, progress, false);
  EXPECT_EQ(std::memcmp(resumed.params.data(), mean.params.data(), mean.params.size() * sizeof(float)), 0);
  // Resumed with another start, the average would mix two schedules: refused.
  TrainingOptions other = second;
  other.average_from = 3;
  EXPECT_NE(std::string(error_of([&] { train(data, other, progress, false); }).what()).find("--average_from"), std::string::npos);
}

TEST(VrnnTraining, OverfitsOneBatch) {
  const Dataset data = sample_data();
  Model model = small_model();
  const std::vector<Dataset::Window> one(data.train.begin(), data.train.begin() + 2);
  const Matrix<float> windows = window_matrix(data, one, model);
  const Layout layout = model.layout();
  BatchTrainer<float> trainer(layout, data.window, 2, 1);
  Adam<float> adam;
  adam.learning_rate = 3e-3;
  Buffer<float> grads;
  double first = 0, last = 0;
  for (int step = 0; step < 400; ++step) {
    const TileLoss l = trainer.gradient(model.params, grads, windows, 7, static_cast<std::uint64_t>(step), 1.0f, true);
    if (step == 0) first = l.reconstruction;
    last = l.reconstruction;
    adam.step(model.params, grads);
  }
  EXPECT_LT(last, 0.25 * first) << first << " -> " << last;
}

TEST(VrnnGeneration, TheOutputDoesNotDependOnTheThreadCount) {
  // 40 sequences are three blocks; one, two or three threads share them out.
  const Model& model = bundled_model("cmu");
  const Eigen::MatrixXd one = generate_features(model, 40, 128, 9, {}, 0, 1.0, 1);
  for (int threads : {2, 3}) EXPECT_EQ(one, generate_features(model, 40, 128, 9, {}, 0, 1.0, threads)) << threads << " threads";
  const DecodeOptions decode{.smooth_hz = 7, .ground = true};
  const std::vector<Decoded> serial = decode_sequences(model, one, 128, start_frame(), decode, 1);
  const std::vector<Decoded> parallel = decode_sequences(model, one, 128, start_frame(), decode, 2);
  ASSERT_EQ(serial.size(), 40u);
  ASSERT_EQ(parallel.size(), 40u);
  for (std::size_t i = 0; i < serial.size(); ++i) {
    ASSERT_EQ(serial[i].clip.motion.frame_count(), 128);
    for (int f = 0; f < 128; ++f) {
      EXPECT_EQ(serial[i].clip.motion.translation(f, 0), parallel[i].clip.motion.translation(f, 0));
      for (int j = 0; j < serial[i].clip.skeleton.size(); ++j)
        EXPECT_EQ(serial[i].clip.motion.rotation(f, j).coeffs(), parallel[i].clip.motion.rotation(f, j).coeffs());
    }
  }
}

TEST(VrnnGeneration, SameSeedSameClipsAndAFaithfulPoseFit) {
  const Model& model = small_model();
  const Eigen::MatrixXd a = generate_features(model, 3, 64, 5), b = generate_features(model, 3, 64, 5),
                        c = generate_features(model, 3, 64, 6);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  // Sequence i does not depend on how many are drawn with it (up to rounding: one row
  // takes other matrix kernels than three).
  EXPECT_TRUE(Eigen::MatrixXd(generate_features(model, 1, 64, 5)).isApprox(Eigen::MatrixXd(a.topRows(1)), 1e-5));
  // Real motion, fitted to the rig: only the variation of its bone lengths is lost.
  const RigMotion rig = rig_of("01_01.amc");
  Model lengths = model;
  Dataset one = sample_data();
  fit_standardization(one, lengths);
  const std::vector<double> features = compute_features(rig);
  std::vector<Vec3> positions = positions_from_features(features.data(), 128, start_frame());
  const PoseFit fit = fit_pose(lengths, positions, 128);
  validate(fit.clip, "fit");
  EXPECT_EQ(fit.clip.skeleton.size(), 19);
  EXPECT_LT(fit.mean_error, 0.03);  // bone lengths of a clip vary a little about their mean
}

TEST(VrnnGeneration, FitIsExactForPositionsOfTheRigItself) {
  const Model& model = small_model();
  Clip clip;
  clip.skeleton = rig_skeleton(model);
  clip.motion = Motion(30, rig_joints, 30, {0});
  for (int f = 0; f < 30; ++f) {
    clip.motion.translation(f, 0) = Vec3(0.01 * f, 0.9, 0);
    for (int j = 0; j < rig_joints; ++j)
      clip.motion.rotation(f, j) = Quat(Eigen::AngleAxisd(0.02 * f * (j % 3), Vec3(0, 1, 0.3 * j).normalized()));
  }
  const PoseFit fit = fit_pose(model, world_positions(clip), 30);
  EXPECT_LT(fit.max_error, 1e-9);
}

TEST(VrnnData, ShortClipsAreSkippedWithANoteAndEmptyFoldersRefused) {
  const fs::path dir = test::temp_dir();
  fs::create_directories(dir / "empty");
  CollectedDiagnostics d;
  Error e = error_of([&] { load_dataset(test::registry(), {dir / "empty"}, DataOptions{}, d, nullptr); });
  EXPECT_NE(std::string(e.what()).find("no motion files"), std::string::npos) << e.what();
  DataOptions long_windows;
  long_windows.window = 100000;
  e = error_of([&] { load_dataset(test::registry(), {test::sample("09_06.bvh")}, long_windows, d, nullptr); });
  EXPECT_NE(std::string(e.what()).find("not enough training data"), std::string::npos) << e.what();
  ASSERT_FALSE(d.notes.empty());
  EXPECT_NE(d.notes.back().find("shorter than a window"), std::string::npos);
}

TEST(VrnnData, NonFiniteValuesAreSkippedNamingTheFile) {
  const fs::path dir = test::temp_dir();
  std::string bvh = test::read_file(test::sample("09_06.bvh"));
  const auto motion = bvh.find("Frame Time");
  const auto line = bvh.find('\n', bvh.find('\n', motion) + 1);
  bvh.replace(bvh.find(' ', line + 2), 1, " nan ");
  test::write_file(dir / "nan.bvh", bvh);
  CollectedDiagnostics d;
  EXPECT_THROW(load_dataset(test::registry(), {dir}, DataOptions{}, d, nullptr), Error);
  ASSERT_FALSE(d.warnings.empty());
  EXPECT_NE(d.warnings[0].find("nan.bvh"), std::string::npos) << d.warnings[0];
}

TEST(VrnnCli, SynthWritesNumberedFilesIdenticalForTheSameSeed) {
  const fs::path dir = test::temp_dir();
  const fs::path model = dir / "small.vrnn";
  save_model(small_model(), model);
  auto r = test::run_mtk(
      {"synth", "vrnn", "--frames", "40", "--count", "3", "--seed", "9", "--model", model.string(), "-o", (dir / "a.bvh").string()});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("pose fit"), std::string::npos);
  r = test::run_mtk(
      {"synth", "vrnn", "--frames", "40", "--count", "3", "--seed", "9", "--model", model.string(), "-o", (dir / "b.bvh").string()});
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* n : {"_000", "_001", "_002"})
    EXPECT_EQ(test::read_file(dir / ("a" + std::string(n) + ".bvh")), test::read_file(dir / ("b" + std::string(n) + ".bvh")));
  EXPECT_NE(test::read_file(dir / "a_000.bvh"), test::read_file(dir / "a_001.bvh"));
  const Clip clip = test::import_path(dir / "a_001.bvh");
  EXPECT_EQ(clip.motion.frame_count(), 40);
  EXPECT_EQ(clip.skeleton.size(), 19);
}

TEST(VrnnCli, TheBundledModelGeneratesWithNoFilesAround) {
  const fs::path dir = test::temp_dir();
  auto r = test::run_mtk({"synth", "vrnn", "--frames", "128", "-o", (dir / "vrnn.bvh").string()});
  ASSERT_EQ(r.status, 0) << r.err;
  const Clip clip = test::import_path(dir / "vrnn.bvh");
  EXPECT_EQ(clip.motion.frame_count(), 128);
  EXPECT_DOUBLE_EQ(clip.motion.frame_rate, 30.0);
  // Standing people: the hips stay between half a metre and 1.3 m above the floor.
  const auto world = world_positions(clip);
  for (int f = 0; f < 128; f += 16) {
    const double hips = world[static_cast<std::size_t>(f) * 19].y();
    EXPECT_GT(hips, 0.5) << f;
    EXPECT_LT(hips, 1.3) << f;
  }
  // The default model is mtk's own; the paper's is bundled beside it, at the paper's sizes.
  const Model bundled = bundled_model();
  EXPECT_EQ(bundled.kind, FeatureKind::rotations);
  EXPECT_TRUE(bundled.record.contains("data"));
  const Model paper = bundled_model("paper");
  EXPECT_EQ(paper.params.size(), 21050u);
  EXPECT_EQ(paper.kind, FeatureKind::positions);
  r = test::run_mtk({"synth", "vrnn", "--model", "paper", "--frames", "16", "-o", (dir / "paper.bvh").string()});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(test::import_path(dir / "paper.bvh").motion.frame_count(), 16);
}

TEST(VrnnCli, BadModelFilesFailClearlyAndWriteNothing) {
  const fs::path dir = test::temp_dir();
  std::string bytes = encode_model(small_model());
  test::write_file(dir / "cut.vrnn", bytes.substr(0, 5000));
  auto r = test::run_mtk({"synth", "vrnn", "--model", (dir / "cut.vrnn").string(), "-o", (dir / "out.bvh").string()});
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("cut.vrnn"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("truncated"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out.bvh"));
  r = test::run_mtk({"synth", "vrnn", "--model", (dir / "missing.vrnn").string(), "-o", (dir / "out.bvh").string()});
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("missing.vrnn"), std::string::npos) << r.err;
}

TEST(VrnnCli, TrainAndFeaturesRefuseBadInput) {
  const fs::path dir = test::temp_dir();
  fs::create_directories(dir / "empty");
  auto r = test::run_mtk({"train", "vrnn", "--data", (dir / "empty").string(), "-o", (dir / "m.vrnn").string()});
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("no motion files"), std::string::npos) << r.err;
  r = test::run_mtk({"train", "vrnn", "--data", test::sample("01_01.amc").string(), "-o", (dir / "m.vrnn").string(), "--epochs", "0"});
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("epochs"), std::string::npos) << r.err;
  r = test::run_mtk({"train", "vrnn", "--data", test::sample("01_01.amc").string(), "-o", (dir / "m.vrnn").string(), "--bogus", "1"});
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("bogus"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "m.vrnn"));
  r = test::run_mtk({"features", test::sample("01_01.amc").string(), "-o", (dir / "f.txt").string()});
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find(".csv or .npy"), std::string::npos) << r.err;
}

TEST(VrnnCli, FeaturesCsvAndNpyHoldTheSameNumbers) {
  const fs::path dir = test::temp_dir();
  ASSERT_EQ(test::run_mtk({"features", test::sample("07_01.amc").string(), "-o", (dir / "f.csv").string()}).status, 0);
  ASSERT_EQ(test::run_mtk({"features", test::sample("07_01.amc").string(), "-o", (dir / "f.npy").string(), "--map", "cmu-asf"}).status, 0);
  const std::string csv = test::read_file(dir / "f.csv"), npy = test::read_file(dir / "f.npy");
  const RigMotion rig = rig_of("07_01.amc");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), rig.frames() + 1);
  EXPECT_EQ(csv.substr(0, 24), "root_y,LeftUpLeg.x,LeftU");
  ASSERT_EQ(npy.substr(1, 5), "NUMPY");
  const std::size_t header = 10 + static_cast<unsigned char>(npy[8]) + 256u * static_cast<unsigned char>(npy[9]);
  EXPECT_EQ(header % 64, 0u);
  ASSERT_EQ(npy.size(), header + static_cast<std::size_t>(rig.frames()) * 58 * sizeof(double));
  const std::vector<double> expected = compute_features(rig);
  double value;
  std::memcpy(&value, npy.data() + header + 60 * sizeof(double), sizeof value);
  EXPECT_EQ(value, expected[60]);
}

// The batch gradient is summed tile by tile in a fixed order, whichever thread ran a tile.
TEST(VrnnTraining, GradientIsBitIdenticalOnOneOrTwoThreads) {
  const Dataset data = sample_data();
  Model model = small_model();
  const Matrix<float> windows = window_matrix(data, data.train, model);
  const Layout layout = model.layout();
  Buffer<float> g1, g2, g3;
  BatchTrainer<float> one(layout, data.window, 2, 1), two(layout, data.window, 2, 2);
  TileLoss a = one.gradient(model.params, g1, windows, 7, 0, 1.0f, true);
  TileLoss b = two.gradient(model.params, g2, windows, 7, 0, 1.0f, true);
  TileLoss c = one.gradient(model.params, g3, windows, 7, 0, 1.0f, true);
  EXPECT_EQ(a.reconstruction, b.reconstruction);
  EXPECT_EQ(a.reconstruction, c.reconstruction);
  EXPECT_EQ(g1, g3);
  EXPECT_EQ(g1, g2);
}
}  // namespace
}  // namespace mtk::vrnn

namespace mtk::vrnn {
namespace {

TEST(VrnnData, RateOverridesMatchWholePathComponentsLongestFirst) {
  const auto rates = parse_rate_overrides("data/cmu-bvh=120;data/cmu-bvh/beemsoft-salsa=60;data/x.bvh=30");
  EXPECT_EQ(rate_override(rates, "data/cmu-bvh/beemsoft-salsa/60/60_04.bvh"), 60);
  EXPECT_EQ(rate_override(rates, "data/cmu-bvh/cgspeed-daz/02/02_01.bvh"), 120);
  EXPECT_EQ(rate_override(rates, "data/cmu-bvh2/a.bvh"), 0) << "a prefix must end at a folder boundary";
  EXPECT_EQ(rate_override(rates, "data/x.bvh"), 30);
  EXPECT_EQ(rate_override(parse_rate_overrides("60"), "anything/at/all.bvh"), 60);
  for (const char* bad : {"fast", "a=0", "a=-1", "a=1e9", "a=b"})
    EXPECT_EQ(test::error_of([&] { parse_rate_overrides(bad); }).code(), ErrorCode::usage) << bad;
}

}  // namespace
}  // namespace mtk::vrnn

namespace mtk::vrnn {
namespace {

TEST(VrnnCli, RateOverridesReachTheDataAndStayWithTheModel) {
  const fs::path dir = test::temp_dir();
  fs::create_directories(dir / "data");
  fs::copy_file(test::sample("01_01.amc"), dir / "data" / "01_01.amc");
  fs::copy_file(test::sample("01.asf"), dir / "data" / "01.asf");
  auto train_at = [&](const std::string& rates) {
    return test::run_mtk({"train", "vrnn", "--data", (dir / "data").string(), "-o", (dir / "m.vrnn").string(), "--epochs", "1", "--batch",
                          "4", "--window", "32", "--hop", "32", "--rates", rates});
  };
  auto r = train_at("60");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(load_model(dir / "m.vrnn").record.at("rates"), "60");
  // 2,751 frames at 120 fps are 688 frames at 30 fps; read as 60 fps they last twice as long.
  EXPECT_NE(r.err.find("1376 frames at 30 fps"), std::string::npos) << r.err;
  r = train_at("nonsense");
  EXPECT_EQ(r.status, 1) << r.err;
}

}  // namespace
}  // namespace mtk::vrnn

namespace mtk::vrnn {
namespace {

TEST(VrnnSteering, TargetControlsAreTheTargetSeenFromTheBody) {
  const Model model = bundled_model("steer");
  ASSERT_TRUE(model.controls);
  BodyFrame body = start_frame();  // the origin, facing +Z, its right -X
  BodyFrame target = start_frame();
  advance(target, 0, 0, 0.5);  // turned by 0.5 rad
  target.origin = Vec3(-1, 0, 2);
  ArrivalTarget goal;
  goal.frame = target;
  goal.height = 0.9;
  for (int k = 0; k < pose_columns; ++k) goal.pose[static_cast<std::size_t>(k)] = model.mean[static_cast<std::size_t>(4 + k)];
  std::vector<float> out(control_columns, 0.0f);
  target_controls(model, body, goal, 15, out.data());
  EXPECT_EQ(out[control_target], 1.0f);
  EXPECT_NEAR(out[control_seconds_left], 0.5, 1e-6);
  EXPECT_NEAR(out[control_target_x], 1.0, 1e-6);  // a metre to its right
  EXPECT_NEAR(out[control_target_z], 2.0, 1e-6);  // two ahead
  EXPECT_NEAR(out[control_target_sin], std::sin(0.5), 1e-6);
  EXPECT_NEAR(out[control_target_cos], std::cos(0.5), 1e-6);
  EXPECT_NEAR(out[control_target_height], 0.9, 1e-6);
  for (int k = 0; k < pose_columns; ++k) EXPECT_NEAR(out[static_cast<std::size_t>(control_target_pose + k)], 0.0, 1e-6);  // the mean pose
  EXPECT_EQ(out[control_velocity], 0.0f);
  EXPECT_EQ(out[control_path], 0.0f);
  // A body that walked a metre towards it and turned the same way sees it nearer, straight on.
  advance(body, 0, 1, 0.5);
  target_controls(model, body, goal, 14, out.data());
  EXPECT_NEAR(out[control_target_sin], 0.0, 1e-6);
  EXPECT_NEAR(std::hypot(out[control_target_x], out[control_target_z]), std::hypot(1.0, 1.0), 1e-6);
}

TEST(VrnnSteering, PathFramesFaceTheWayTheyGoAndHoldWhereThePathStands) {
  GroundPath path;
  path.t = {0, 2, 3};
  path.x = {0, 2, 2};  // 1 m/s along +X, then standing at (2, 0) for a second
  path.z = {0, 0, 0};
  const std::vector<BodyFrame> frames = path_frames(path, 120, 0);
  ASSERT_EQ(frames.size(), 120u);
  EXPECT_NEAR(frames[30].origin.x(), 1.0, 1e-9);
  EXPECT_NEAR(frames[100].origin.x(), 2.0, 1e-9);  // held past its end
  for (int f : {0, 30, 90, 119}) {
    const Vec3 forward = frames[static_cast<std::size_t>(f)].rotation.col(2);
    EXPECT_NEAR(forward.x(), 1.0, 1e-9) << f;  // standing keeps the direction it came in
    // From +Z to +X is a quarter turn to the left: a negative yaw in the features' convention.
    EXPECT_NEAR(relative_heading(start_frame(), frames[static_cast<std::size_t>(f)]), -std::acos(0.0), 1e-9) << f;
  }
  // 90 degrees to the left of travel: a body facing +Z has its left at +X, so one facing
  // +X has its left at -Z.
  const Vec3 left = path_frames(path, 10, std::acos(0.0))[5].rotation.col(2);
  EXPECT_NEAR(left.z(), -1.0, 1e-9);
}

}  // namespace
}  // namespace mtk::vrnn
