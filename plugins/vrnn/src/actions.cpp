#include "actions.hpp"

#include "controls.hpp"
#include "dataset.hpp"
#include "evaluation.hpp"
#include "rig.hpp"

#include <mtk/error.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>

namespace mtk::vrnn {

namespace {

std::vector<std::string> split_tabs(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t tab = line.find('\t', start);
    out.push_back(line.substr(start, tab == std::string::npos ? std::string::npos : tab - start));
    if (tab == std::string::npos) return out;
    start = tab + 1;
  }
}

}  // namespace

ActionTable read_action_table(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw Error(ErrorCode::io, "cannot read the action labels", SourceLocation{file.string(), 0, 0});
  ActionTable table;
  table.source = file;
  std::string line;
  int number = 0, key_column = -1, action_column = -1;
  auto fail = [&](const std::string& why) { return Error(ErrorCode::bad_input, why, SourceLocation{file.string(), number, 0}); };
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> fields = split_tabs(line);
    if (key_column < 0) {
      for (std::size_t k = 0; k < fields.size(); ++k) {
        if (fields[k] == "key") key_column = static_cast<int>(k);
        if (fields[k] == "action") action_column = static_cast<int>(k);
      }
      if (key_column < 0 || action_column < 0) throw fail("the header must name the columns 'key' and 'action' (tab-separated)");
      continue;
    }
    const std::size_t need = static_cast<std::size_t>(std::max(key_column, action_column));
    if (fields.size() <= need) throw fail("a row needs its key and action, tab-separated");
    std::string key = fields[static_cast<std::size_t>(key_column)];
    const std::string& action = fields[static_cast<std::size_t>(action_column)];
    if (key.empty() || key == "/") throw fail("empty key");
    if (action.empty() || action.size() > 64 ||
        !std::all_of(action.begin(), action.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }))
      throw fail("an action is a name of letters, digits and '_' (got '" + action + "')");
    int index = static_cast<int>(std::find(table.actions.begin(), table.actions.end(), action) - table.actions.begin());
    if (index == static_cast<int>(table.actions.size())) table.actions.push_back(action);
    const bool folder = key.back() == '/';
    if (folder) key.pop_back();
    auto& into = folder ? table.folders : table.trials;
    if (!into.emplace(key, index).second) throw fail("'" + key + "' is labelled twice");
  }
  if (key_column < 0)
    throw Error(ErrorCode::bad_input, "no header: the file must name the columns 'key' and 'action'", SourceLocation{file.string(), 0, 0});
  if (table.actions.empty()) throw Error(ErrorCode::bad_input, "no labelled row", SourceLocation{file.string(), 0, 0});
  return table;
}

int action_of(const ActionTable& table, const std::string& source) {
  const std::filesystem::path path(source);
  constexpr std::string_view trial = "cmu trial ";
  if (const std::string key = source_key(source); key.starts_with(trial))
    if (const auto t = table.trials.find(key.substr(trial.size())); t != table.trials.end()) return t->second;
  for (std::filesystem::path folder = path.parent_path(); !folder.empty() && folder != folder.parent_path(); folder = folder.parent_path())
    if (const auto f = table.folders.find(folder.filename().string()); f != table.folders.end()) return f->second;
  return -1;
}

LearnedActions label_clips(Dataset& data, const ActionTable& table, int min_windows) {
  std::vector<int> label(data.clips.size(), -1), windows(table.actions.size(), 0);
  for (std::size_t c = 0; c < data.clips.size(); ++c) label[c] = action_of(table, data.clips[c].source);
  for (const auto& w : data.train)
    if (const int a = label[static_cast<std::size_t>(w.clip)]; a >= 0) ++windows[static_cast<std::size_t>(a)];
  std::vector<int> index(table.actions.size(), -1);
  LearnedActions kept;
  for (std::size_t a = 0; a < table.actions.size(); ++a)
    if (windows[a] >= min_windows) {
      index[a] = static_cast<int>(kept.names.size());
      kept.names.push_back(table.actions[a]);
      kept.train_windows.push_back(windows[a]);
    }
  for (std::size_t c = 0; c < data.clips.size(); ++c) data.clips[c].action = label[c] >= 0 ? index[static_cast<std::size_t>(label[c])] : -1;
  return kept;
}

int action_offset(const Model& model) {
  if (model.actions.empty()) return -1;
  return feature_count(model.kind, model.contacts) + (model.controls ? control_columns : 0);
}

int action_index(const Model& model, const std::string& name) {
  std::string known;
  for (std::size_t a = 0; a < model.actions.size(); ++a) {
    if (model.actions[a] == name) return static_cast<int>(a);
    known += (a ? ", " : "") + model.actions[a];
  }
  if (model.actions.empty())
    throw Error(ErrorCode::usage, "--action needs a model that learned actions: --model action (bundled) or one trained with --actions");
  throw Error(ErrorCode::usage, "the model learned no action '" + name + "'; it knows " + known);
}

void write_action(const Model& model, int action, float* row) {
  const int offset = action_offset(model);
  if (offset < 0) return;
  std::fill_n(row + offset, model.actions.size(), 0.0f);
  if (action >= 0) row[offset + action] = 1.0f;
}

std::vector<int> starts_of_action(const Model& model, int action) {
  std::vector<int> out;
  for (int s = 0; s < model.start_count(); ++s)
    if (action < 0 ||
        (static_cast<std::size_t>(s) < model.start_actions.size() && model.start_actions[static_cast<std::size_t>(s)] == action))
      out.push_back(s);
  return out;
}

const std::array<const char*, descriptor_count> descriptor_names = {
    "root_speed", "root_speed_sd", "hips_height",     "hips_height_sd",  "vertical_speed", "turn_rate",  "sideways_speed", "hand_speed",
    "foot_speed", "hand_height",   "hand_height_max", "foot_height_p90", "flight",         "trunk_tilt", "hand_spread",    "leg_bend"};

Descriptors window_descriptors(const std::vector<Vec3>& positions, int first, int frames) {
  auto p = [&](int f, int j) -> const Vec3& {
    return positions[static_cast<std::size_t>(first + f) * rig_joints + static_cast<std::size_t>(j)];
  };
  constexpr std::array<int, 2> hands = {left_hand, right_hand}, ankles = {left_foot, right_foot};
  const double floor = clip_floor(std::span<const Vec3>(positions).subspan(static_cast<std::size_t>(first) * rig_joints,
                                                                           static_cast<std::size_t>(frames) * rig_joints));
  auto across = [&](int f) -> Vec3 { return p(f, left_up_leg) - p(f, right_up_leg); };
  // Of forward = up x across, on the ground.
  auto heading = [](const Vec3& side) { return std::atan2(-side.z(), side.x()); };
  Descriptors d{};
  std::vector<double> speeds, ankle_heights;
  double vertical = 0, turn = 0, sideways = 0, hand_speed = 0, foot_speed = 0;
  for (int f = 1; f < frames; ++f) {
    const Vec3 v = (p(f, hips) - p(f - 1, hips)) * feature_fps;
    speeds.push_back(std::hypot(v.x(), v.z()));
    vertical += std::abs(v.y());
    const Vec3 side = across(f);
    double dh = heading(side) - heading(across(f - 1));
    dh = std::remainder(dh, 2 * std::numbers::pi);
    turn += std::abs(dh) * feature_fps;
    const double norm = std::hypot(side.x(), side.z());
    if (norm > 0) sideways += std::abs((v.x() * side.x() + v.z() * side.z()) / norm);
    for (int j : hands) hand_speed += ((p(f, j) - p(f, hips)) - (p(f - 1, j) - p(f - 1, hips))).norm() * feature_fps / 2;
    for (int j : ankles) foot_speed += ((p(f, j) - p(f, hips)) - (p(f - 1, j) - p(f - 1, hips))).norm() * feature_fps / 2;
  }
  const double steps = frames - 1;
  double mean_speed = 0;
  for (double s : speeds) mean_speed += s / steps;
  double speed_var = 0;
  for (double s : speeds) speed_var += (s - mean_speed) * (s - mean_speed) / steps;
  double hip_height = 0, hip_var = 0, hand_height = 0, hand_max = -1e9, flight = 0, tilt = 0, spread = 0, bend = 0;
  for (int f = 0; f < frames; ++f) hip_height += (p(f, hips).y() - floor) / frames;
  for (int f = 0; f < frames; ++f) {
    const double h = p(f, hips).y() - floor;
    hip_var += (h - hip_height) * (h - hip_height) / frames;
    double lowest = 1e9;
    for (int j : foot_joints) lowest = std::min(lowest, p(f, j).y() - floor);
    if (lowest > 0.08) flight += 1.0 / frames;
    for (int j : hands) {
      hand_height += (p(f, j).y() - p(f, hips).y()) / (2.0 * frames);
      hand_max = std::max(hand_max, p(f, j).y() - p(f, neck1).y());
    }
    for (int j : ankles) ankle_heights.push_back(p(f, j).y() - floor);
    const Vec3 trunk = p(f, neck1) - p(f, hips);
    tilt += std::acos(std::clamp(trunk.y() / std::max(1e-9, trunk.norm()), -1.0, 1.0)) / frames;
    spread += (p(f, left_hand) - p(f, right_hand)).norm() / frames;
    for (const auto& [up, knee, foot] : {std::array<int, 3>{left_up_leg, left_leg, left_foot}, {right_up_leg, right_leg, right_foot}}) {
      const double chain = (p(f, knee) - p(f, up)).norm() + (p(f, foot) - p(f, knee)).norm();
      bend += (chain > 0 ? (p(f, foot) - p(f, up)).norm() / chain : 1.0) / (2.0 * frames);
    }
  }
  d = {mean_speed,
       std::sqrt(speed_var),
       hip_height,
       std::sqrt(hip_var),
       vertical / steps,
       turn / steps,
       sideways / steps,
       hand_speed / steps,
       foot_speed / steps,
       hand_height,
       hand_max,
       quantile(std::move(ankle_heights), 0.9),
       flight,
       tilt,
       spread,
       bend};
  return d;
}

std::vector<double> ActionClassifier::probabilities(const Descriptors& d) const {
  const std::size_t k = actions.size(), width = descriptor_count + 1;
  std::vector<double> score(k);
  for (std::size_t c = 0; c < k; ++c) {
    double s = weights[c * width + descriptor_count];
    for (int i = 0; i < descriptor_count; ++i) {
      const std::size_t u = static_cast<std::size_t>(i);
      s += weights[c * width + u] * (d[u] - mean[u]) / stdev[u];
    }
    score[c] = s;
  }
  const double top = *std::max_element(score.begin(), score.end());
  double sum = 0;
  for (double& s : score) sum += (s = std::exp(s - top));
  for (double& s : score) s /= sum;
  return score;
}

std::vector<double> ActionClassifier::clip_probabilities(const std::vector<Vec3>& positions, int frames) const {
  if (frames < classifier_window) return {};
  std::vector<double> total(actions.size(), 0.0);
  int windows = 0;
  for (int first = 0; first + classifier_window <= frames; first += classifier_hop, ++windows) {
    const std::vector<double> p = probabilities(window_descriptors(positions, first, classifier_window));
    for (std::size_t c = 0; c < p.size(); ++c) total[c] += p[c];
  }
  for (double& t : total) t /= windows;
  return total;
}

int most_likely(const std::vector<double>& probabilities) {
  return probabilities.empty() ? -1
                               : static_cast<int>(std::max_element(probabilities.begin(), probabilities.end()) - probabilities.begin());
}

int ActionClassifier::classify(const std::vector<Vec3>& positions, int frames) const {
  return most_likely(clip_probabilities(positions, frames));
}

nlohmann::json ActionClassifier::to_json() const {
  nlohmann::json out;
  out["actions"] = actions;
  out["descriptors"] = std::vector<std::string>(descriptor_names.begin(), descriptor_names.end());
  out["mean"] = std::vector<double>(mean.begin(), mean.end());
  out["stdev"] = std::vector<double>(stdev.begin(), stdev.end());
  out["weights"] = weights;
  out["window"] = classifier_window;
  out["hop"] = classifier_hop;
  return out;
}

ActionClassifier train_classifier(const std::vector<Descriptors>& windows, const std::vector<int>& labels,
                                  const std::vector<std::string>& actions) {
  if (windows.empty() || windows.size() != labels.size()) throw Error(ErrorCode::internal, "no labelled window to train the classifier");
  ActionClassifier out;
  out.actions = actions;
  const std::size_t n = windows.size(), k = actions.size(), width = descriptor_count + 1;
  for (int i = 0; i < descriptor_count; ++i) {
    const std::size_t u = static_cast<std::size_t>(i);
    double sum = 0, sum2 = 0;
    for (const Descriptors& w : windows) sum += w[u], sum2 += w[u] * w[u];
    out.mean[u] = sum / static_cast<double>(n);
    const double var = std::max(0.0, sum2 / static_cast<double>(n) - out.mean[u] * out.mean[u]);
    out.stdev[u] = std::sqrt(var) > 1e-9 ? std::sqrt(var) : 1.0;
  }
  std::vector<double> count(k, 0.0);
  for (int l : labels) count[static_cast<std::size_t>(l)] += 1;
  std::vector<double> x(n * width);
  for (std::size_t i = 0; i < n; ++i) {
    for (int j = 0; j < descriptor_count; ++j) {
      const std::size_t u = static_cast<std::size_t>(j);
      x[i * width + u] = (windows[i][u] - out.mean[u]) / out.stdev[u];
    }
    x[i * width + descriptor_count] = 1.0;
  }
  // Each class weighs as much in total as every other present one.
  std::vector<double> weight(n);
  double total = 0;
  for (std::size_t i = 0; i < n; ++i) total += weight[i] = 1.0 / count[static_cast<std::size_t>(labels[i])];
  for (double& w : weight) w /= total;
  out.weights.assign(k * width, 0.0);
  constexpr double rate = 0.5, penalty = 1e-3;
  std::vector<double> gradient(k * width), score(k);
  for (int iteration = 0; iteration < 3000; ++iteration) {
    std::fill(gradient.begin(), gradient.end(), 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      const double* row = &x[i * width];
      double top = -1e300;
      for (std::size_t c = 0; c < k; ++c) {
        double s = 0;
        for (std::size_t u = 0; u < width; ++u) s += out.weights[c * width + u] * row[u];
        score[c] = s, top = std::max(top, s);
      }
      double sum = 0;
      for (double& s : score) sum += (s = std::exp(s - top));
      for (std::size_t c = 0; c < k; ++c) {
        const double residual = (score[c] / sum - (static_cast<std::size_t>(labels[i]) == c ? 1.0 : 0.0)) * weight[i];
        for (std::size_t u = 0; u < width; ++u) gradient[c * width + u] += residual * row[u];
      }
    }
    for (std::size_t c = 0; c < k; ++c)
      for (std::size_t u = 0; u < width; ++u) {
        const double w = out.weights[c * width + u];
        out.weights[c * width + u] =
            w - rate * (gradient[c * width + u] + (u < static_cast<std::size_t>(descriptor_count) ? penalty * w : 0));
      }
  }
  return out;
}

}  // namespace mtk::vrnn
