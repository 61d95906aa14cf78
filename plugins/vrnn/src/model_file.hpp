#pragma once
// The trained model and its file. Layout (little-endian):
//   8 bytes  magic "MTKVRNN\n"
//   u32      format version (model_format_version)
//   u32      header length H
//   u64      blob length B
//   u32      CRC-32 of the H + B bytes that follow
//   H bytes  JSON header: sizes, options, standardization, rig rest offsets, training record,
//            and the list of blobs (name, float count) in file order
//   B bytes  float32 blobs: "params" (the flat parameter buffer), "starts" (standardized
//            snippets of training frames that generation starts from), and in a checkpoint
//            the Adam moments and the best parameters so far
// Everything is checked on load: magic, version, sizes against the file, checksum, JSON,
// dimensions, blob sizes against the layout, finite values.

#include "../model/vrnn.hpp"
#include "rotations.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace mtk::vrnn {

constexpr std::uint32_t model_format_version = 1;

struct Model {
  Config config;
  FeatureKind kind = FeatureKind::positions;  // what a frame vector holds (dims.x of them)
  bool contacts = false;                      // the frame vector ends in the two contact columns
  bool controls = false;                      // ... then the steering columns (controls.hpp)
  std::vector<std::string> actions;           // ... then one column per action learned (actions.hpp)
  double kl_weight = 1.0;
  std::vector<double> mean, stdev;              // per feature, for standardization
  std::array<Vec3, rig_joints> rest_offsets{};  // the rig skeleton generated clips use
  Buffer<float> params;
  // Snippets of start_frames standardized training frames each: a sequence is generated
  // after one of them (its noise stream picks which), so sequences start from different
  // real poses. Empty: every sequence starts from the zero state.
  Buffer<float> starts;
  int start_frames = 0;
  std::vector<int> start_actions;  // a model with actions: each start's (-1: unlabelled)
  int start_count() const {
    return start_frames > 0
               ? static_cast<int>(starts.size() / (static_cast<std::size_t>(start_frames) * static_cast<std::size_t>(config.dims.x)))
               : 0;
  }
  nlohmann::json record = nlohmann::json::object();  // how it was trained, losses, ...
  std::map<std::string, Buffer<float>> extra;        // checkpoint state (Adam moments, best)
  nlohmann::json state = nlohmann::json::object();   // checkpoint counters

  Layout layout() const { return Layout(config.dims); }
};

std::string encode_model(const Model& model);
// `what` names the source in errors (a path, or "the bundled model").
Model decode_model(std::string_view bytes, const std::string& what);

void save_model(const Model& model, const std::filesystem::path& path);  // atomic
Model load_model(const std::filesystem::path& path);

// A model committed under plugins/vrnn/models/, compiled into the plugin: "cmu" (the
// default) or "paper".
Model bundled_model(const std::string& name = "cmu");

}  // namespace mtk::vrnn
