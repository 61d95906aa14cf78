#include "steer_eval.hpp"

#include "actions.hpp"
#include "evaluation.hpp"
#include "rig.hpp"
#include "steer.hpp"

#include <mtk/fk.hpp>
#include <mtk/io.hpp>
#include <mtk/ops/frame_of_reference.hpp>
#include <mtk/plugin/registry.hpp>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <set>

#include <unistd.h>

namespace mtk::vrnn {

namespace {

// A clip as a user gets it from its BVH file: rig joints' world positions and rotations.
struct ReadBack {
  int frames = 0;
  std::vector<Vec3> positions;  // frames x 19
  std::vector<Quat> rotations;  // frames x 19, global
  const Vec3& p(int f, int j) const { return positions[static_cast<std::size_t>(f) * rig_joints + static_cast<std::size_t>(j)]; }
  const Quat& q(int f, int j) const { return rotations[static_cast<std::size_t>(f) * rig_joints + static_cast<std::size_t>(j)]; }
};

ReadBack read_back(const Registry& registry, const Clip& clip, const std::filesystem::path& save, const std::string& name,
                   Diagnostics& diagnostics) {
  const Clip back = through_bvh_clip(registry, clip, save, name, diagnostics);
  ReadBack out;
  out.frames = back.motion.frame_count();
  out.positions = rig_positions(back, name).positions;
  std::array<int, rig_joints> index{};
  for (int j = 0; j < rig_joints; ++j) {
    index[static_cast<std::size_t>(j)] = back.skeleton.find(rig_names[static_cast<std::size_t>(j)]);
    if (index[static_cast<std::size_t>(j)] < 0) throw Error(ErrorCode::internal, "a rig joint is missing from " + name);
  }
  std::vector<Quat> world(static_cast<std::size_t>(back.skeleton.size()));
  std::vector<Vec3> where(static_cast<std::size_t>(back.skeleton.size()));
  out.rotations.resize(static_cast<std::size_t>(out.frames) * rig_joints);
  for (int f = 0; f < out.frames; ++f) {
    world_pose(back.skeleton, back.motion, f, world, where);
    for (int j = 0; j < rig_joints; ++j)
      out.rotations[static_cast<std::size_t>(f) * rig_joints + static_cast<std::size_t>(j)] =
          world[static_cast<std::size_t>(index[static_cast<std::size_t>(j)])];
  }
  return out;
}

// Frames [first, first + count) of a clip, on its own skeleton.
Clip frames_of(const Clip& clip, int first, int count) {
  Clip out = clip;
  out.motion = clip.motion.slice(first, first + count);
  return out;
}

double jerk_at(const ReadBack& r, int t) {
  double sum = 0;
  for (int j = 0; j < rig_joints; ++j) sum += (r.p(t, j) - 3 * r.p(t - 1, j) + 3 * r.p(t - 2, j) - r.p(t - 3, j)).norm();
  return sum / rig_joints * feature_fps * feature_fps * feature_fps;
}

// Global quaternions as features over frames [from, to), each on the hemisphere of the
// reference's (and the reference made continuous in time).
std::vector<std::vector<double>> quaternion_tracks(const ReadBack& r, const ReadBack& reference, int from, int to) {
  std::vector<std::vector<double>> tracks(rig_joints * 4, std::vector<double>(static_cast<std::size_t>(to - from)));
  for (int j = 0; j < rig_joints; ++j) {
    Quat previous = reference.q(from, j);
    for (int f = from; f < to; ++f) {
      Quat ref = reference.q(f, j);
      if (ref.coeffs().dot(previous.coeffs()) < 0) ref.coeffs() = -ref.coeffs();
      previous = ref;
      Quat q = &r == &reference ? ref : r.q(f, j);
      if (q.coeffs().dot(ref.coeffs()) < 0) q.coeffs() = -q.coeffs();
      const double c[4] = {q.w(), q.x(), q.y(), q.z()};
      for (int k = 0; k < 4; ++k) tracks[static_cast<std::size_t>(4 * j + k)][static_cast<std::size_t>(f - from)] = c[k];
    }
  }
  return tracks;
}

// NPSS of one window: power spectra (DFT over time) of every track, each normalized to
// sum to one, compared by the earth mover's distance of their cumulative sums, weighted
// by the reference track's share of the total power.
double npss(const std::vector<std::vector<double>>& real, const std::vector<std::vector<double>>& made) {
  double weighted = 0, total = 0;
  for (std::size_t k = 0; k < real.size(); ++k) {
    const std::size_t n = real[k].size();
    std::vector<double> pr(n), pm(n);
    for (std::size_t u = 0; u < n; ++u) {
      std::complex<double> a = 0, b = 0;
      for (std::size_t t = 0; t < n; ++t) {
        const std::complex<double> w = std::polar(1.0, -2 * std::numbers::pi * static_cast<double>(u * t) / static_cast<double>(n));
        a += real[k][t] * w, b += made[k][t] * w;
      }
      pr[u] = std::norm(a), pm[u] = std::norm(b);
    }
    double sr = 0, sm = 0;
    for (std::size_t u = 0; u < n; ++u) sr += pr[u], sm += pm[u];
    if (sr <= 0) continue;
    double cr = 0, cm = 0, emd = 0;
    for (std::size_t u = 0; u < n; ++u) {
      cr += pr[u] / sr, cm += sm > 0 ? pm[u] / sm : 0;
      emd += std::abs(cr - cm);
    }
    weighted += sr * emd, total += sr;
  }
  return total > 0 ? weighted / total : 0;
}

// Foot skating (evaluation.hpp's rule) over the frame pairs (t - 1, t), t in [from, to).
std::pair<long, long> skating(const ReadBack& r, int from, int to, double floor) {
  long skate = 0, feet = 0;
  for (int t = from; t < to; ++t)
    for (int j : foot_joints) {
      const Vec3 &a = r.p(t, j), &b = r.p(t - 1, j);
      const double speed = std::hypot(a.x() - b.x(), a.z() - b.z()) * feature_fps;
      ++feet;
      if (a.y() - floor < 0.05 && b.y() - floor < 0.05 && speed > 0.5) ++skate;
    }
  return {skate, feet};
}

struct Sums {
  double position = 0, l2q = 0, npss = 0, last = 0, jerk_start = 0, jerk_arrival = 0;
  long skate = 0, feet = 0;
  int windows = 0;
};

nlohmann::json figures(const Sums& s, const Sums& real) {
  const double n = std::max(1, s.windows);
  nlohmann::json j = {{"position_m", s.position / n},
                      {"l2q", s.l2q / n},
                      {"npss", s.npss / n},
                      {"foot_skating", s.feet ? static_cast<double>(s.skate) / static_cast<double>(s.feet) : 0.0},
                      {"last_frame_to_target_m", s.last / n}};
  if (real.jerk_start > 0)
    j["junction_jerk_ratio"] = {{"start", s.jerk_start / real.jerk_start}, {"arrival", s.jerk_arrival / real.jerk_arrival}};
  return j;
}

std::set<int> held_out_clips(const Dataset& data) {
  std::set<int> out;
  for (const auto& w : data.test)
    if (!data.clips[static_cast<std::size_t>(w.clip)].mirrored) out.insert(w.clip);
  return out;
}

}  // namespace

nlohmann::json evaluate_inbetween(const Model& model, Dataset& data, const SteerEvaluationOptions& options) {
  if (!options.registry) throw Error(ErrorCode::internal, "the evaluation needs the registry");
  require_controls(model, "--task inbetween");
  const Registry& registry = *options.registry;
  const Synthesizer& synthesizer = registry.synthesizer("vrnn");
  WarningsOnly quiet;
  quiet.to = options.diagnostics;
  constexpr int context = 10, hop = 40, after = 3;
  constexpr std::array<int, 4> lengths = {5, 15, 30, 45};
  const std::array<const char*, 3> methods = {"vrnn", "zero_velocity", "interpolation"};
  std::array<std::array<Sums, 3>, lengths.size()> sums{};
  std::array<Sums, lengths.size()> real{};
  OptionValues synth = options.synthesis_options;
  synth["prime_frames"] = std::to_string(context);
  synth["keep_prime"] = "true";
  if (!options.save.empty())
    for (const char* m : {"vrnn", "zero_velocity", "interpolation", "real"}) std::filesystem::create_directories(options.save / m);
  const std::set<int> clips = held_out_clips(data);
  int clip_count = 0;
  std::uint64_t sequence = 0;
  for (int c : clips) {
    const auto& source = data.clips[static_cast<std::size_t>(c)];
    if (!source.clip) throw Error(ErrorCode::internal, "the evaluation needs the data's clips");
    const Clip& file = *source.clip;  // the held-out clip as a user converts it (its own skeleton)
    const Clip rig = fit_pose(model.rest_offsets, source.positions, source.frames).clip;  // on the model's rig
    bool used = false;
    for (std::size_t li = 0; li < lengths.size(); ++li) {
      const int L = lengths[li];
      const int span = context + L + 1 + after;
      for (int s = 0; s + span <= source.frames; s += hop) {
        used = true;
        char stem[96];
        std::snprintf(stem, sizeof stem, "%04d_%05d_%02d.bvh", c, s, L);
        const std::string name = stem;
        auto folder = [&](const char* m) { return options.save.empty() ? options.save : options.save / m; };
        const ReadBack truth = read_back(registry, frames_of(rig, s, span), folder("real"), name, quiet);
        // The methods' clips: context + transition, then the real target and after.
        std::array<Clip, 3> made;
        const Clip past = frames_of(file, s, context), target = frames_of(file, s + context + L, 1);
        std::vector<Clip> generated = registry.synthesize(synthesizer, L, 1, options.seed + sequence++, synth, quiet, &past, &target);
        made[0] = std::move(generated.at(0));
        made[1] = frames_of(rig, s, context + L);
        made[2] = made[1];
        const int last = s + context - 1, goal = s + context + L;
        for (int k = 1; k <= L; ++k) {
          const double u = static_cast<double>(k) / (L + 1);
          for (int j = 0; j < rig.skeleton.size(); ++j) {
            made[1].motion.rotation(context - 1 + k, j) = rig.motion.rotation(last, j);
            made[2].motion.rotation(context - 1 + k, j) = rig.motion.rotation(last, j).slerp(u, rig.motion.rotation(goal, j));
          }
          made[1].motion.translation(context - 1 + k, 0) = rig.motion.translation(last, 0);
          made[2].motion.translation(context - 1 + k, 0) = (1 - u) * rig.motion.translation(last, 0) + u * rig.motion.translation(goal, 0);
        }
        const double floor = clip_floor(truth.positions);
        {
          real[li].windows++;
          real[li].jerk_start += (jerk_at(truth, context) + jerk_at(truth, context + 1) + jerk_at(truth, context + 2)) / 3;
          real[li].jerk_arrival += (jerk_at(truth, context + L) + jerk_at(truth, context + L + 1) + jerk_at(truth, context + L + 2)) / 3;
          const auto [sk, ft] = skating(truth, context, context + L, floor);
          real[li].skate += sk, real[li].feet += ft;
          double last_gap = 0;
          for (int j = 0; j < rig_joints; ++j) last_gap += (truth.p(context + L - 1, j) - truth.p(context + L, j)).norm();
          real[li].last += last_gap / rig_joints;
        }
        for (std::size_t m = 0; m < methods.size(); ++m) {
          if (made[m].motion.frame_count() != context + L)
            throw Error(ErrorCode::internal, std::string(methods[m]) + " made " + std::to_string(made[m].motion.frame_count()) + " frames");
          const ReadBack got = read_back(registry, made[m], folder(methods[m]), name, quiet);
          // The measured sequence: the method's frames, then the real target and after.
          ReadBack whole = got;
          for (int f = context + L; f < span; ++f)
            for (int j = 0; j < rig_joints; ++j) whole.positions.push_back(truth.p(f, j)), whole.rotations.push_back(truth.q(f, j));
          whole.frames = span;
          Sums& a = sums[li][m];
          ++a.windows;
          double position = 0, l2q = 0;
          for (int f = context; f < context + L; ++f) {
            double frame_q = 0;
            for (int j = 0; j < rig_joints; ++j) {
              position += (whole.p(f, j) - truth.p(f, j)).norm();
              Quat q = whole.q(f, j);
              if (q.coeffs().dot(truth.q(f, j).coeffs()) < 0) q.coeffs() = -q.coeffs();
              frame_q += (q.coeffs() - truth.q(f, j).coeffs()).squaredNorm();
            }
            l2q += std::sqrt(frame_q);
          }
          a.position += position / (L * rig_joints);
          a.l2q += l2q / L;
          a.npss += npss(quaternion_tracks(truth, truth, context, context + L), quaternion_tracks(whole, truth, context, context + L));
          const auto [sk, ft] = skating(whole, context, context + L, floor);
          a.skate += sk, a.feet += ft;
          double last_gap = 0;
          for (int j = 0; j < rig_joints; ++j) last_gap += (whole.p(context + L - 1, j) - truth.p(context + L, j)).norm();
          a.last += last_gap / rig_joints;
          a.jerk_start += (jerk_at(whole, context) + jerk_at(whole, context + 1) + jerk_at(whole, context + 2)) / 3;
          a.jerk_arrival += (jerk_at(whole, context + L) + jerk_at(whole, context + L + 1) + jerk_at(whole, context + L + 2)) / 3;
        }
      }
    }
    clip_count += used;
  }
  if (real[0].windows == 0) throw Error(ErrorCode::bad_input, "no held-out clip is long enough for a window of 10 + 5 + 4 frames");
  nlohmann::json report = {
      {"task", "inbetween"}, {"held_out_clips", clip_count}, {"context", context}, {"hop", hop}, {"lengths", nlohmann::json::array()}};
  for (std::size_t li = 0; li < lengths.size(); ++li) {
    nlohmann::json row = {{"frames", lengths[li]}, {"windows", real[li].windows}};
    for (std::size_t m = 0; m < methods.size(); ++m) row[methods[m]] = figures(sums[li][m], real[li]);
    row["real"] = {{"foot_skating", real[li].feet ? static_cast<double>(real[li].skate) / static_cast<double>(real[li].feet) : 0.0},
                   {"last_frame_to_target_m", real[li].last / std::max(1, real[li].windows)}};
    const double interp = row["interpolation"]["position_m"].get<double>();
    row["vrnn_position_over_interpolation"] = interp > 0 ? row["vrnn"]["position_m"].get<double>() / interp : 0.0;
    report["lengths"].push_back(row);
  }
  return report;
}

nlohmann::json evaluate_path(const Model& model, Dataset& data, const SteerEvaluationOptions& options) {
  if (!options.registry) throw Error(ErrorCode::internal, "the evaluation needs the registry");
  require_controls(model, "--task path");
  const Registry& registry = *options.registry;
  const Synthesizer& synthesizer = registry.synthesizer("vrnn");
  WarningsOnly quiet;
  quiet.to = options.diagnostics;
  constexpr double seconds = 10;
  const int frames = static_cast<int>(seconds * feature_fps);
  struct Shape {
    const char* name;
    double speed;
    std::function<Vec3(double)> at;  // ground position at time t
  };
  const std::vector<Shape> shapes = {
      {"line_1.3", 1.3, [](double t) { return Vec3(0, 0, 1.3 * t); }},
      {"circle_r2_1.0", 1.0, [](double t) { return Vec3(2 - 2 * std::cos(t / 2), 0, 2 * std::sin(t / 2)); }},
  };
  const std::filesystem::path folder =
      options.save.empty() ? std::filesystem::temp_directory_path() / ("mtk-path-eval-" + std::to_string(::getpid())) : options.save;
  std::filesystem::create_directories(folder);
  nlohmann::json report = {{"task", "path"}, {"seconds", seconds}, {"samples", options.samples}, {"paths", nlohmann::json::array()}};
  // Real skating: the held-out clips as converted, read back.
  long real_skate = 0, real_feet = 0;
  for (int c : held_out_clips(data)) {
    const auto& source = data.clips[static_cast<std::size_t>(c)];
    const ReadBack r = read_back(registry, *source.clip, {}, "real.bvh", quiet);
    const auto [sk, ft] = skating(r, 1, r.frames, clip_floor(r.positions));
    real_skate += sk, real_feet += ft;
  }
  const double real_skating = real_feet ? static_cast<double>(real_skate) / static_cast<double>(real_feet) : 0.0;
  for (const Shape& shape : shapes) {
    const std::filesystem::path csv = folder / (std::string(shape.name) + ".csv");
    {
      std::ofstream out(csv);
      out << "t,x,z\n";
      char line[96];
      for (int k = 0; k <= static_cast<int>(seconds * 10); ++k) {
        const double t = k / 10.0;
        const Vec3 p = shape.at(t);
        std::snprintf(line, sizeof line, "%.3f,%.6f,%.6f\n", t, p.x(), p.z());
        out << line;
      }
      if (!out) throw Error(ErrorCode::io, "cannot write the path file", SourceLocation{csv.string(), 0, 0});
    }
    OptionValues synth = options.synthesis_options;
    synth["path"] = csv.string();
    const std::vector<Clip> clips = registry.synthesize(synthesizer, frames, options.samples, options.seed, synth, quiet);
    std::vector<Vec3> dense;
    for (int f = 0; f <= frames * 4; ++f) dense.push_back(shape.at(f / (4 * feature_fps)));
    double mean_sum = 0, worst = 0, speed_sum = 0;
    long skate = 0, feet = 0;
    for (std::size_t i = 0; i < clips.size(); ++i) {
      const ReadBack r = read_back(registry, clips[i], options.save.empty() ? std::filesystem::path() : folder / shape.name,
                                   std::string(shape.name) + "_" + std::to_string(i) + ".bvh", quiet);
      double sum = 0;
      for (int f = 0; f < r.frames; ++f) {
        const Vec3 root(r.p(f, hips).x(), 0, r.p(f, hips).z());
        double nearest = std::numeric_limits<double>::infinity();
        for (std::size_t k = 0; k + 1 < dense.size(); ++k) {
          const Vec3 a = dense[k], b = dense[k + 1], ab = b - a;
          const double u = ab.squaredNorm() > 0 ? std::clamp((root - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
          nearest = std::min(nearest, (root - (a + u * ab)).norm());
        }
        sum += nearest, worst = std::max(worst, nearest);
      }
      mean_sum += sum / r.frames;
      double speed_error = 0;
      int spans = 0;
      for (int f = 0; f + 30 < r.frames; ++f, ++spans) {
        const Vec3 a(r.p(f, hips).x(), 0, r.p(f, hips).z()), b(r.p(f + 30, hips).x(), 0, r.p(f + 30, hips).z());
        speed_error += std::abs((b - a).norm() - (shape.at((f + 30) / feature_fps) - shape.at(f / feature_fps)).norm());
      }
      speed_sum += spans ? speed_error / spans : 0;
      const auto [sk, ft] = skating(r, 1, r.frames, clip_floor(r.positions));
      skate += sk, feet += ft;
    }
    const double n = static_cast<double>(std::max<std::size_t>(1, clips.size()));
    report["paths"].push_back({{"path", shape.name},
                               {"speed_m_per_s", shape.speed},
                               {"mean_root_distance_m", mean_sum / n},
                               {"max_root_distance_m", worst},
                               {"speed_error_m_per_s", speed_sum / n},
                               {"foot_skating", feet ? static_cast<double>(skate) / static_cast<double>(feet) : 0.0},
                               {"real_foot_skating", real_skating}});
  }
  if (options.save.empty()) std::filesystem::remove_all(folder);
  return report;
}

nlohmann::json evaluate_actions(const Model& model, Dataset& data, const SteerEvaluationOptions& options) {
  if (!options.registry) throw Error(ErrorCode::internal, "the evaluation needs the registry");
  if (model.actions.empty()) action_index(model, "");  // throws: the model learned no action
  const Registry& registry = *options.registry;
  const Synthesizer& synthesizer = registry.synthesizer("vrnn");
  WarningsOnly quiet;
  quiet.to = options.diagnostics;
  // The labels the model trained with, by source (its record), so the classifier learns
  // the same actions from the same clips' neighbours.
  // By source_key, as the split matches them: the data may be reached by another path.
  std::map<std::string, int> labelled;
  if (model.record.contains("actions") && model.record["actions"].contains("sources"))
    for (const auto& [source, name] : model.record["actions"]["sources"].items()) {
      const auto it =
          name.is_string() ? std::find(model.actions.begin(), model.actions.end(), name.get<std::string>()) : model.actions.end();
      if (it != model.actions.end()) labelled[source_key(source)] = static_cast<int>(it - model.actions.begin());
    }
  auto label_of = [&](const Dataset::ClipFeatures& c) {
    const auto it = labelled.find(source_key(c.source));
    return it == labelled.end() ? -1 : it->second;
  };
  std::set<int> train_clips, held_out;
  for (const auto& w : data.train) train_clips.insert(w.clip);
  for (const auto* set : {&data.test, &data.validation})
    for (const auto& w : *set) held_out.insert(w.clip);
  const std::filesystem::path save = options.save;
  // Real clips as a user converts them, read back; the classifier learns from the training
  // clips' windows and is checked on the held-out clips.
  std::vector<Descriptors> windows;
  std::vector<int> labels;
  struct RealClip {
    std::vector<Vec3> positions;
    int frames, action;
  };
  std::vector<RealClip> real;
  nlohmann::json real_files = nlohmann::json::array();
  for (int pass = 0; pass < 2; ++pass)
    for (int c : pass == 0 ? train_clips : held_out) {
      const auto& clip = data.clips[static_cast<std::size_t>(c)];
      const int action = label_of(clip);
      if (clip.mirrored || !clip.clip || action < 0) continue;
      const std::string name = std::string(pass == 0 ? "train_" : "held_out_") + std::to_string(c) + ".bvh";
      const ReadBack r = read_back(registry, *clip.clip, save.empty() ? save : save / "real", name, quiet);
      if (r.frames < classifier_window) continue;
      real_files.push_back(
          {{"file", "real/" + name}, {"action", model.actions[static_cast<std::size_t>(action)]}, {"trained_on", pass == 0}});
      if (pass == 0)
        for (int first = 0; first + classifier_window <= r.frames; first += classifier_hop)
          windows.push_back(window_descriptors(r.positions, first, classifier_window)), labels.push_back(action);
      else
        real.push_back({r.positions, r.frames, action});
    }
  if (windows.empty())
    throw Error(ErrorCode::bad_input, "no labelled training clip of the model is in the data to train the classifier on");
  const ActionClassifier classifier = train_classifier(windows, labels, model.actions);
  const std::size_t k = model.actions.size();
  nlohmann::json report = {{"task", "action"}, {"classifier", classifier.to_json()}, {"samples", options.samples}};
  // The classifier's own accuracy: on the training windows, and on the held-out clips.
  int right = 0;
  for (std::size_t i = 0; i < windows.size(); ++i) {
    right += most_likely(classifier.probabilities(windows[i])) == labels[i];
  }
  report["classifier_train_windows"] = windows.size();
  report["classifier_train_accuracy"] = static_cast<double>(right) / static_cast<double>(windows.size());
  std::vector<int> real_right(k, 0), real_count(k, 0);
  for (const RealClip& c : real) {
    ++real_count[static_cast<std::size_t>(c.action)];
    real_right[static_cast<std::size_t>(c.action)] += classifier.classify(c.positions, c.frames) == c.action;
  }
  // Generated clips of each action, as `mtk synth vrnn --action A --frames 128` makes them;
  // and as many unasked, the share of which shows each action by chance.
  constexpr int frames = 128;
  nlohmann::json rows = nlohmann::json::array();
  nlohmann::json files = nlohmann::json::array();
  double accuracy_sum = 0;
  int asked = 0;
  std::vector<int> unasked(k, 0);
  int unasked_total = 0;
  for (int a = -1; a < static_cast<int>(k); ++a) {
    OptionValues synth = options.synthesis_options;
    if (a >= 0) synth["action"] = model.actions[static_cast<std::size_t>(a)];
    const std::string stem = a >= 0 ? model.actions[static_cast<std::size_t>(a)] : std::string("unasked");
    const std::vector<Clip> clips = registry.synthesize(synthesizer, frames, options.samples, options.seed, synth, quiet);
    std::vector<int> confusion(k, 0);
    long skate = 0, feet = 0;
    for (std::size_t i = 0; i < clips.size(); ++i) {
      const std::string name = stem + "_" + std::to_string(i) + ".bvh";
      const ReadBack r = read_back(registry, clips[i], save.empty() ? save : save / "generated", name, quiet);
      const std::vector<double> probabilities = classifier.clip_probabilities(r.positions, r.frames);
      const int label = most_likely(probabilities);
      if (label >= 0) ++confusion[static_cast<std::size_t>(label)];
      const auto [sk, ft] = skating(r, 1, r.frames, clip_floor(r.positions));
      skate += sk, feet += ft;
      files.push_back(
          {{"file", "generated/" + name},
           {"asked", a >= 0 ? nlohmann::json(stem) : nlohmann::json(nullptr)},
           {"classified", label >= 0 ? nlohmann::json(model.actions[static_cast<std::size_t>(label)]) : nlohmann::json(nullptr)},
           {"probabilities", probabilities}});
    }
    if (a < 0) {
      unasked = confusion, unasked_total = static_cast<int>(clips.size());
      continue;
    }
    nlohmann::json by_label;
    for (std::size_t c = 0; c < k; ++c) by_label[model.actions[c]] = confusion[c];
    const double accuracy =
        clips.empty() ? 0.0 : static_cast<double>(confusion[static_cast<std::size_t>(a)]) / static_cast<double>(clips.size());
    accuracy_sum += accuracy, ++asked;
    rows.push_back({{"action", stem},
                    {"generated", clips.size()},
                    {"accuracy", accuracy},
                    {"classified_as", by_label},
                    {"unasked_share", unasked_total ? static_cast<double>(unasked[static_cast<std::size_t>(a)]) / unasked_total : 0.0},
                    {"real_held_out_clips", real_count[static_cast<std::size_t>(a)]},
                    {"real_held_out_accuracy", real_count[static_cast<std::size_t>(a)]
                                                   ? nlohmann::json(static_cast<double>(real_right[static_cast<std::size_t>(a)]) /
                                                                    real_count[static_cast<std::size_t>(a)])
                                                   : nlohmann::json(nullptr)},
                    {"foot_skating", feet ? static_cast<double>(skate) / static_cast<double>(feet) : 0.0}});
  }
  int real_total = 0, real_hits = 0;
  for (std::size_t c = 0; c < k; ++c) real_total += real_count[c], real_hits += real_right[c];
  report["actions"] = rows;
  report["mean_accuracy"] = asked ? accuracy_sum / asked : 0.0;
  report["real_held_out_clips"] = real_total;
  report["real_held_out_accuracy"] = real_total ? static_cast<double>(real_hits) / real_total : 0.0;
  if (!save.empty()) {
    FileOutputSink out(save / "classifier.json");
    out.stream() << nlohmann::json({{"classifier", classifier.to_json()}, {"files", files}, {"real", real_files}}).dump(1) << "\n";
    out.commit();
  }
  return report;
}

std::string steer_table(const nlohmann::json& report) {
  std::string out;
  char line[256];
  if (report.at("task") == "action") {
    std::snprintf(line, sizeof line,
                  "actions, %d clips of 128 frames each, files read back; classifier (softmax on %zu window descriptors): %.0f %% of its "
                  "training windows, %.0f %% of %d held-out real clips\n",
                  report.at("samples").get<int>(), static_cast<std::size_t>(descriptor_count),
                  100 * report.at("classifier_train_accuracy").get<double>(), 100 * report.at("real_held_out_accuracy").get<double>(),
                  report.at("real_held_out_clips").get<int>());
    out += line;
    out += "action         classified as asked  unasked share  held-out real  skating\n";
    for (const auto& row : report.at("actions")) {
      const auto& real = row.at("real_held_out_accuracy");
      std::snprintf(line, sizeof line, "%-13s  %18.1f %%  %11.1f %%  %s  %7.4f\n", row.at("action").get<std::string>().c_str(),
                    100 * row.at("accuracy").get<double>(), 100 * row.at("unasked_share").get<double>(),
                    real.is_null() ? "         none"
                                   : (std::to_string(static_cast<int>(std::lround(100 * real.get<double>()))) + " % of " +
                                      std::to_string(row.at("real_held_out_clips").get<int>()))
                                         .c_str(),
                    row.at("foot_skating").get<double>());
      out += line;
    }
    std::snprintf(line, sizeof line, "mean: %.1f %% classified as asked\n", 100 * report.at("mean_accuracy").get<double>());
    out += line;
    return out;
  }
  if (report.at("task") == "inbetween") {
    std::snprintf(line, sizeof line, "in-betweening on %d held-out clips (context %d frames, windows every %d), files read back\n",
                  report.at("held_out_clips").get<int>(), report.at("context").get<int>(), report.at("hop").get<int>());
    out += line;
    out += "frames windows  method          position(m)  L2Q     NPSS    skating  last->target(m)  jerk start/arrival\n";
    for (const auto& row : report.at("lengths")) {
      for (const char* m : {"vrnn", "zero_velocity", "interpolation"}) {
        const auto& f = row.at(m);
        std::snprintf(line, sizeof line, "%6d %7d  %-14s  %11.4f  %6.4f  %6.4f  %7.4f  %15.4f  %.2f/%.2f\n", row.at("frames").get<int>(),
                      row.at("windows").get<int>(), m, f.at("position_m").get<double>(), f.at("l2q").get<double>(),
                      f.at("npss").get<double>(), f.at("foot_skating").get<double>(), f.at("last_frame_to_target_m").get<double>(),
                      f.at("junction_jerk_ratio").at("start").get<double>(), f.at("junction_jerk_ratio").at("arrival").get<double>());
        out += line;
      }
      std::snprintf(line, sizeof line, "%6d %7d  %-14s  %11s  %6s  %6s  %7.4f  %15.4f\n", row.at("frames").get<int>(),
                    row.at("windows").get<int>(), "real", "", "", "", row.at("real").at("foot_skating").get<double>(),
                    row.at("real").at("last_frame_to_target_m").get<double>());
      out += line;
      std::snprintf(line, sizeof line, "       vrnn position / interpolation: %.3f\n",
                    row.at("vrnn_position_over_interpolation").get<double>());
      out += line;
    }
  } else {
    std::snprintf(line, sizeof line, "path following, %d clips per path of %.0f s, files read back\n", report.at("samples").get<int>(),
                  report.at("seconds").get<double>());
    out += line;
    out += "path            mean dist(m)  max dist(m)  speed err(m/s)  skating  real skating\n";
    for (const auto& p : report.at("paths")) {
      std::snprintf(line, sizeof line, "%-14s  %12.3f  %11.3f  %14.3f  %7.4f  %12.4f\n", p.at("path").get<std::string>().c_str(),
                    p.at("mean_root_distance_m").get<double>(), p.at("max_root_distance_m").get<double>(),
                    p.at("speed_error_m_per_s").get<double>(), p.at("foot_skating").get<double>(), p.at("real_foot_skating").get<double>());
      out += line;
    }
  }
  return out;
}

}  // namespace mtk::vrnn
