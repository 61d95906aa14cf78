#include "steer.hpp"

#include "actions.hpp"
#include "controls.hpp"

#include <mtk/error.hpp>
#include <mtk/fk.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace mtk::vrnn {

std::vector<double> model_features(const Model& model, const RigMotion& rig) {
  if (model.kind == FeatureKind::positions) return compute_features(rig);
  const std::vector<double> rotations = rotation_features(rig, model.rest_offsets);
  return model.contacts ? with_contact_columns(rotations, rotation_dims, rig.positions) : rotations;
}

void require_controls(const Model& model, const std::string& what) {
  if (!model.controls)
    throw Error(ErrorCode::usage, what + " needs a model that learned steering: --model steer (bundled) or one trained with --controls");
}

std::vector<double> with_controls(const Model& model, const double* rows, int frames) {
  const int dims = feature_count(model.kind, model.contacts), x = model.config.dims.x;
  std::vector<double> out(static_cast<std::size_t>(frames) * static_cast<std::size_t>(x), 0.0);
  for (int f = 0; f < frames; ++f)
    std::copy(rows + static_cast<std::size_t>(f) * static_cast<std::size_t>(dims),
              rows + static_cast<std::size_t>(f + 1) * static_cast<std::size_t>(dims), out.begin() + static_cast<std::ptrdiff_t>(f) * x);
  return out;
}

void with_action(const Model& model, int action, std::vector<double>& rows) {
  const int offset = action_offset(model), x = model.config.dims.x;
  if (offset < 0 || action < 0) return;
  for (std::size_t at = static_cast<std::size_t>(offset + action); at < rows.size(); at += static_cast<std::size_t>(x)) rows[at] = 1.0;
}

namespace {

double destandardized(const Model& model, const float* row, int k) {
  return row[k] * model.stdev[static_cast<std::size_t>(k)] + model.mean[static_cast<std::size_t>(k)];
}

// The body frame of a generated row after `previous`: its displacement and yaw rate.
void step_body(const Model& model, const float* row, BodyFrame& body) {
  advance(body, destandardized(model, row, rotation_vx), destandardized(model, row, rotation_vz), destandardized(model, row, rotation_wy));
}

// The rotation taking `from` to `to`, the short way round.
Quat offset_between(const Quat& from, const Quat& to) {
  Quat d = (to * from.conjugate()).normalized();
  if (d.w() < 0) d.coeffs() = -d.coeffs();
  return d;
}

// Joins a decoded clip to both ends: frames [0, from) are the decoded past, [from, end) the
// generated frames, the last of them the model's arrival. The past becomes the given
// clip's last `from` frames exactly (grounding had moved it); the generated frames are
// bent so they leave the real last past frame and end on the target: each joint's
// rotation offset and the root's position offset at either end blended by a smoothstep,
// which meets the past with zero slope and reaches the target fully.
void join_ends(Clip& clip, int from, const Clip& past, const Clip& target) {
  const int last = clip.motion.frame_count() - 1, span = last - from + 1, joints = clip.skeleton.size();
  const int before = past.motion.frame_count() - 1;  // the real last past frame
  std::vector<Quat> start(static_cast<std::size_t>(joints)), end(static_cast<std::size_t>(joints));
  for (int j = 0; j < joints; ++j) {
    start[static_cast<std::size_t>(j)] = offset_between(clip.motion.rotation(from - 1, j), past.motion.rotation(before, j));
    end[static_cast<std::size_t>(j)] = offset_between(clip.motion.rotation(last, j), target.motion.rotation(0, j));
  }
  const Vec3 start_shift = past.motion.translation(before, 0) - clip.motion.translation(from - 1, 0);
  const Vec3 end_shift = target.motion.translation(0, 0) - clip.motion.translation(last, 0);
  for (int f = from; f <= last; ++f) {
    const double s = static_cast<double>(f - from + 1) / span, w = s * s * (3 - 2 * s);
    for (int j = 0; j < joints; ++j) {
      const Quat bend =
          Quat::Identity().slerp(w, end[static_cast<std::size_t>(j)]) * Quat::Identity().slerp(1 - w, start[static_cast<std::size_t>(j)]);
      clip.motion.rotation(f, j) = (bend * clip.motion.rotation(f, j)).normalized();
    }
    clip.motion.translation(f, 0) += w * end_shift + (1 - w) * start_shift;
  }
  for (int f = 0; f < from; ++f) {
    const int g = before - (from - 1) + f;
    for (int j = 0; j < joints; ++j) clip.motion.rotation(f, j) = past.motion.rotation(g, j);
    clip.motion.translation(f, 0) = past.motion.translation(g, 0);
  }
}

}  // namespace

namespace {

// The first of `rows` (the target's features) posed on the model's rig at its body frame.
Clip pose_of(const Model& model, const std::vector<double>& rows, const std::vector<BodyFrame>& bodies) {
  return clip_from_rotation_features(rows.data(), 1, model.rest_offsets, bodies.front(), feature_count(model.kind, model.contacts));
}

}  // namespace

Clip target_pose(const Model& model, const RigMotion& target) { return pose_of(model, model_features(model, target), body_frames(target)); }

std::vector<Clip> inbetween(const Model& model, const RigMotion& past, const RigMotion& target, int frames, int read_frames, bool keep_past,
                            const GenerationSettings& settings) {
  require_controls(model, "in-betweening");
  const int n = past.frames();
  if (n < 2) throw Error(ErrorCode::bad_input, "a clip to continue needs at least 2 frames", SourceLocation{past.source, 0, 0});
  if (target.frames() < 1) throw Error(ErrorCode::bad_input, "the target clip has no frame", SourceLocation{target.source, 0, 0});
  const int dims = feature_count(model.kind, model.contacts), x = model.config.dims.x, controls = control_offset(model);
  const std::vector<double> past_rows = model_features(model, past), target_rows = model_features(model, target);
  const std::vector<BodyFrame> past_bodies = body_frames(past), target_bodies = body_frames(target);
  const ArrivalTarget goal = arrival_target(target_rows.data(), dims, target_bodies, target.frames(), 0, target.frames() >= 2);
  // What the model reads first: the last frames of `past`, each told how far the target is.
  const int read = std::clamp(read_frames, 1, n);
  std::vector<double> primed =
      with_controls(model, past_rows.data() + static_cast<std::size_t>(n - read) * static_cast<std::size_t>(dims), read);
  with_action(model, settings.action, primed);
  std::vector<float> column(static_cast<std::size_t>(control_columns));
  for (int p = 0; p < read; ++p) {
    const int f = n - read + p;
    std::fill(column.begin(), column.end(), 0.0f);
    target_controls(model, past_bodies[static_cast<std::size_t>(f)], goal, (n - 1 - f) + frames + 1, column.data());
    std::copy(column.begin(), column.end(), primed.begin() + static_cast<std::ptrdiff_t>(p) * x + controls);
  }
  // The generated frames 0..frames-1 are the transition, frame `frames` the model's arrival.
  // Each clip is the best of `candidates` drawn: the one whose own arrival frame is nearest
  // the target (mean joint distance), so the least of it is bent.
  const int candidates = std::max(1, settings.candidates), drawn = settings.count * candidates;
  std::vector<BodyFrame> body(static_cast<std::size_t>(drawn), past_bodies.back());
  const FrameFeed feed = [&](int sequence, int step, float* row) {
    BodyFrame& b = body[static_cast<std::size_t>(sequence)];
    step_body(model, row, b);
    std::fill_n(row + controls, control_columns, 0.0f);
    if (frames - step > 0) target_controls(model, b, goal, frames - step, row + controls);
    write_action(model, settings.action, row);
  };
  const Eigen::MatrixXd all =
      generate_features(model, drawn, frames + 1, settings.seed, primed, read, settings.temperature, settings.threads, 0,
                        settings.latent_correlation, feed, {}, settings.action >= 0 ? settings.action_guidance : 0);
  const Clip arrival = pose_of(model, target_rows, target_bodies);
  const std::vector<Vec3> goal_pose = world_positions(arrival);
  Eigen::MatrixXd features(settings.count, all.cols());
  for (int i = 0; i < settings.count; ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (int c = 0; c < candidates; ++c) {
      const int s = i * candidates + c;
      const Eigen::RowVectorXd row = all.row(s).segment(static_cast<Eigen::Index>(frames) * x, x);
      const std::vector<Vec3> pose =
          world_positions(clip_from_rotation_features(row.data(), 1, model.rest_offsets, body[static_cast<std::size_t>(s)], x));
      double distance = 0;
      for (int j = 0; j < rig_joints; ++j) distance += (pose[static_cast<std::size_t>(j)] - goal_pose[static_cast<std::size_t>(j)]).norm();
      if (distance < best) best = distance, features.row(i) = all.row(s);
    }
  }
  // Decoded after the rows of `past` the output keeps (its last one alone without it: the
  // continuation's velocities are relative to it).
  const int kept = keep_past ? n : 1;
  const std::vector<double> before =
      with_controls(model, past_rows.data() + static_cast<std::size_t>(n - kept) * static_cast<std::size_t>(dims), kept);
  std::vector<Decoded> decoded = decode_sequences(model, features, frames + 1, past_bodies[static_cast<std::size_t>(n - kept)],
                                                  settings.decode, settings.threads, before);
  const Clip real_past = fit_pose(model.rest_offsets, past.positions, n).clip;
  std::vector<Clip> clips;
  for (Decoded& d : decoded) {
    Clip clip = std::move(d.clip);
    join_ends(clip, kept, real_past, arrival);
    const int total = clip.motion.frame_count();
    clip.motion = clip.motion.slice(keep_past ? 0 : 1, total - 1);  // the target frame itself is the user's
    clips.push_back(std::move(clip));
  }
  return clips;
}

namespace {

[[noreturn]] void path_error(const std::string& source, int line, const std::string& why) {
  throw Error(ErrorCode::bad_input, why, SourceLocation{source, line, 0});
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) {
    const auto a = cell.find_first_not_of(" \t\r"), b = cell.find_last_not_of(" \t\r");
    cells.push_back(a == std::string::npos ? std::string() : cell.substr(a, b - a + 1));
  }
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

}  // namespace

GroundPath read_path(const std::filesystem::path& file) {
  GroundPath path;
  path.source = file.string();
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(ErrorCode::io, "cannot read the path file", SourceLocation{path.source, 0, 0});
  std::string line;
  int number = 0;
  std::vector<std::string> header;
  while (header.empty() && std::getline(in, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") != std::string::npos) header = split_csv(line);
  }
  int column[3] = {-1, -1, -1};
  const char* names[3] = {"t", "x", "z"};
  for (std::size_t k = 0; k < header.size(); ++k)
    for (int c = 0; c < 3; ++c)
      if (header[k] == names[c]) column[c] = static_cast<int>(k);
  for (int c = 0; c < 3; ++c)
    if (column[c] < 0)
      path_error(path.source, std::max(number, 1),
                 std::string("the path's header has no column '") + names[c] +
                     "' (it needs t,x,z: seconds and metres on the ground of the Y-up world)");
  constexpr std::size_t max_rows = 10'000'000;
  while (std::getline(in, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (path.t.size() >= max_rows) path_error(path.source, number, "the path has more than 10 million rows");
    const std::vector<std::string> cells = split_csv(line);
    double value[3];
    for (int c = 0; c < 3; ++c) {
      if (static_cast<std::size_t>(column[c]) >= cells.size())
        path_error(path.source, number, std::string("the row has no value for '") + names[c] + "'");
      const std::string& cell = cells[static_cast<std::size_t>(column[c])];
      const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), value[c]);
      if (ec != std::errc() || end != cell.data() + cell.size() || cell.empty() || !std::isfinite(value[c]))
        path_error(path.source, number, std::string("'") + cell + "' is not a finite number (column " + names[c] + ")");
    }
    if (!path.t.empty()) {
      const double dt = value[0] - path.t.back();
      if (!(dt > 0))
        path_error(path.source, number,
                   "times must increase from row to row (" + std::to_string(value[0]) + " after " + std::to_string(path.t.back()) + ")");
      const double speed = std::hypot(value[1] - path.x.back(), value[2] - path.z.back()) / dt;
      if (speed > max_path_speed) {
        char text[200];
        std::snprintf(text, sizeof text,
                      "the path moves at %.1f m/s here; the model follows paths from standing to running, up to %.0f m/s", speed,
                      max_path_speed);
        path_error(path.source, number, text);
      }
    }
    path.t.push_back(value[0]), path.x.push_back(value[1]), path.z.push_back(value[2]);
  }
  if (path.t.size() < 2) path_error(path.source, number, "a path needs at least two rows of t,x,z");
  return path;
}

std::vector<BodyFrame> path_frames(const GroundPath& path, int frames, double facing) {
  const std::size_t rows = path.t.size();
  auto at = [&](double s) {
    s = std::clamp(s, path.t.front(), path.t.back());
    const std::size_t k =
        std::min<std::size_t>(rows - 2, static_cast<std::size_t>(std::upper_bound(path.t.begin(), path.t.end(), s) - path.t.begin()) - 1);
    const double u = (s - path.t[k]) / (path.t[k + 1] - path.t[k]);
    return Vec3(path.x[k] + u * (path.x[k + 1] - path.x[k]), 0, path.z[k] + u * (path.z[k + 1] - path.z[k]));
  };
  const double c = std::cos(facing), s = std::sin(facing);
  std::vector<Vec3> direction(static_cast<std::size_t>(frames));
  // The direction of travel over +-0.2 s; where the path moves less than 2 cm in that time
  // it stands, and keeps the direction it had (the first it takes, before it moves).
  constexpr double half = 0.2, standing = 0.02;
  int known = -1;
  for (int f = 0; f < frames; ++f) {
    const double time = path.t.front() + f / feature_fps;
    const Vec3 d = at(time + half) - at(time - half);
    if (d.norm() >= standing) {
      direction[static_cast<std::size_t>(f)] = d.normalized();
      if (known < 0)
        for (int g = 0; g < f; ++g) direction[static_cast<std::size_t>(g)] = direction[static_cast<std::size_t>(f)];
      known = f;
    } else if (known >= 0) {
      direction[static_cast<std::size_t>(f)] = direction[static_cast<std::size_t>(known)];
    }
  }
  if (known < 0)
    for (auto& d : direction) d = Vec3(0, 0, 1);
  std::vector<BodyFrame> out(static_cast<std::size_t>(frames));
  for (int f = 0; f < frames; ++f) {
    const Vec3& d = direction[static_cast<std::size_t>(f)];
    const Vec3 forward(c * d.x() + s * d.z(), 0, -s * d.x() + c * d.z()), up(0, 1, 0);
    BodyFrame& b = out[static_cast<std::size_t>(f)];
    b.rotation.col(0) = forward.cross(up);
    b.rotation.col(1) = up;
    b.rotation.col(2) = forward;
    b.origin = at(path.t.front() + f / feature_fps);
  }
  return out;
}

std::vector<Clip> follow_path(const Model& model, const std::vector<BodyFrame>& path, int frames, const GenerationSettings& settings) {
  require_controls(model, "following a path");
  if (static_cast<int>(path.size()) < frames + path_frames_beyond)
    throw Error(ErrorCode::internal, "path frames do not reach past the clip's end");
  const int controls = control_offset(model);
  std::vector<BodyFrame> body(static_cast<std::size_t>(settings.count), path.front());
  const FrameFeed feed = [&](int sequence, int step, float* row) {
    BodyFrame& b = body[static_cast<std::size_t>(sequence)];
    if (step > 0) step_body(model, row, b);  // the first frame is placed at the path's start
    std::fill_n(row + controls, control_columns, 0.0f);
    std::array<BodyFrame, 3> ahead;
    for (std::size_t k = 0; k < ahead.size(); ++k) ahead[k] = path[static_cast<std::size_t>(step + path_lookahead[k])];
    path_controls(b, ahead, row + controls);
    write_action(model, settings.action, row);
  };
  const Eigen::MatrixXd features = generate_features(model, settings.count, frames, settings.seed, {}, 0, settings.temperature,
                                                     settings.threads, 0, settings.latent_correlation, feed,
                                                     settings.action >= 0 ? starts_of_action(model, settings.action) : std::vector<int>{},
                                                     settings.action >= 0 ? settings.action_guidance : 0);
  std::vector<Decoded> decoded = decode_sequences(model, features, frames, path.front(), settings.decode, settings.threads);
  std::vector<Clip> clips;
  for (Decoded& d : decoded) clips.push_back(std::move(d.clip));
  return clips;
}

}  // namespace mtk::vrnn
