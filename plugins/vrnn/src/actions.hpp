#pragma once
// Actions: a model trained with `--actions LABELS` reads, after its features (and steering
// columns), one column per action it learned, the asked action's set to 1 (none set: no
// action asked). Like the steering columns they are read, never predicted. The labels come
// from a table of trials and folders (plugins/vrnn/models/cmu_actions.tsv, made from CMU's
// own trial descriptions by scripts/cmu_action_labels.py); a clip the table does not name
// trains with no action.
//
// Whether generated motion shows its action is measured by a classifier trained on real
// clips (descriptors of 64-frame windows of world joint positions, softmax regression),
// `mtk eval vrnn --task action`.

#include "model_file.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace mtk::vrnn {

struct Dataset;

// Training: the share of windows that read no action though their clip has one, so the
// model also generates unasked.
constexpr double unasked_action_share = 0.2;
// An action with fewer training windows than this is not learned (too little to learn from).
constexpr int minimum_action_windows = 8;
// The classifier-free guidance of an asked action (generate.hpp) unless the model records
// its own ("action_guidance") or the request says.
constexpr double default_action_guidance = 1.0;

// Trial (SS_TT, as CMU's file names start) or folder name -> action.
struct ActionTable {
  std::filesystem::path source;
  std::vector<std::string> actions;  // in the order the table first names them
  std::map<std::string, int> trials, folders;
};
// A tab-separated file: '#' comments, a header naming `key` and `action`, then rows; a key
// ending in '/' is a folder. Errors name the file and line.
ActionTable read_action_table(const std::filesystem::path& file);
// The action of a clip read from `source` (a path): its trial's, else the nearest enclosing
// folder's; -1 when the table names neither.
int action_of(const ActionTable& table, const std::string& source);

// Labels every clip of `data` (mirror images with their source) and returns the actions the
// model learns: those with at least `min_windows` training windows, in table order, with
// their window counts; clips of other actions are unlabelled (Dataset::ClipFeatures::action
// -1), indices into the result.
struct LearnedActions {
  std::vector<std::string> names;
  std::vector<int> train_windows;
};
LearnedActions label_clips(Dataset& data, const ActionTable& table, int min_windows);

// Where a model's action columns start in its frame vector (-1: it learned none).
int action_offset(const Model& model);
// The index of `name` among the model's actions; throws Error(usage) listing them otherwise.
int action_index(const Model& model, const std::string& name);
// Writes the model's action columns of one standardized row: `action`'s 1, the others 0 (all
// 0 for -1). Nothing for a model without actions.
void write_action(const Model& model, int action, float* row);
// The model's starts that show `action` (every start when -1).
std::vector<int> starts_of_action(const Model& model, int action);

// The classifier. Descriptors of a window of world positions (frames x 19, metres, Y up,
// 30 fps): speeds, heights above the window's floor, flight, turning, arm and leg use.
constexpr int classifier_window = 64, classifier_hop = 16;
constexpr int descriptor_count = 16;
using Descriptors = std::array<double, descriptor_count>;
extern const std::array<const char*, descriptor_count> descriptor_names;
Descriptors window_descriptors(const std::vector<Vec3>& positions, int first, int frames);

struct ActionClassifier {
  std::vector<std::string> actions;
  Descriptors mean{}, stdev{};
  std::vector<double> weights;  // actions x (descriptors + 1), the bias last
  // Class probabilities of one window.
  std::vector<double> probabilities(const Descriptors& d) const;
  // A clip (frames x 19): the action whose mean probability over its windows
  // (classifier_window frames, classifier_hop apart) is highest; -1 for a clip shorter than a window.
  int classify(const std::vector<Vec3>& positions, int frames) const;
  // The mean probabilities over a clip's windows (empty for a clip shorter than a window).
  std::vector<double> clip_probabilities(const std::vector<Vec3>& positions, int frames) const;
  nlohmann::json to_json() const;
};
// The index of the highest probability (-1 for none).
int most_likely(const std::vector<double>& probabilities);
// Softmax regression with an L2 penalty on standardized descriptors, classes weighted by the
// inverse of their window counts so a rare action counts as much as walking; deterministic.
ActionClassifier train_classifier(const std::vector<Descriptors>& windows, const std::vector<int>& labels,
                                  const std::vector<std::string>& actions);

}  // namespace mtk::vrnn
