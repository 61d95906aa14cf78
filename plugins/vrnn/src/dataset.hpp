#pragma once
// Training data: every motion file under the given folders, brought onto the rig, turned
// into features, cut into windows (128 frames, hop 64). The split is by clip: whole files
// (with their mirror images) go to training, validation or test, about 80/10/10 of the
// frames, drawn with a fixed seed, so no held-out frame was seen in training.

#include "rotations.hpp"

#include <mtk/io.hpp>
#include <mtk/plugin/input_spec.hpp>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace mtk {
class Registry;
}

namespace mtk::vrnn {

// Frame rates to use instead of what files state, by path prefix ("" matches every file).
struct RateOverride {
  std::string path;
  double fps = 0;
};
// "60" or "dir/a=60;dir/b/x.bvh=30"; throws Error(usage) for anything else.
std::vector<RateOverride> parse_rate_overrides(const std::string& text);
// The override for `file` (the longest matching path), or 0.
double rate_override(const std::vector<RateOverride>& overrides, const std::filesystem::path& file);

struct DataOptions {
  std::string map = "auto";
  std::vector<RateOverride> rates;
  int window = 128;
  int hop = 64;
  std::uint64_t split_seed = 1;
  bool mirror = false;  // add every clip mirrored left to right (it stays in its source's split)
  // Sources to hold out for testing (a model's stored split); empty: draw the split.
  std::vector<std::string> test_sources, validation_sources;
  bool keep_clips = false;  // keep each clip on the rig (ClipFeatures::clip), for the product evaluation
};

struct Dataset {
  struct ClipFeatures {
    std::string source;
    bool mirrored = false;
    int action = -1;  // labelled by label_clips (actions.hpp); -1: none
    int frames = 0;
    std::vector<Vec3> positions;                   // frames x 19, metres, Y up (as to_rig gives them)
    std::vector<double> features;                  // frames x dims
    std::vector<BodyFrame> bodies;                 // rotation features: each frame's body frame (the trajectory they integrate)
    std::array<double, rig_joints> bone_length{};  // mean distance to the parent over the clip
    std::shared_ptr<const Clip> clip;              // rig_clip of the file (keep_clips; not for mirror images)
  };
  std::vector<ClipFeatures> clips;
  // Windows as (clip, first frame), split.
  struct Window {
    int clip;
    int first;
  };
  std::vector<Window> train, validation, test;
  std::vector<std::string> skipped;  // "file: why", for the notes
  int window = 128;
  FeatureKind kind = FeatureKind::positions;
  bool contacts = false;  // features end in the contact columns
  int dims = feature_dims;

  // One window's features, frames x dims.
  const double* frames_of(const Window& w) const {
    return clips[static_cast<std::size_t>(w.clip)].features.data() + static_cast<std::size_t>(w.first) * static_cast<std::size_t>(dims);
  }
  // The sources of the clips in a split, each once (mirror images share their source).
  std::vector<std::string> sources(const std::vector<Window>& windows) const;
};

// Recomputes every clip's features as rotations of the rig with these rest offsets, with
// the contact columns after them when `contacts`.
void use_rotation_features(Dataset& data, const RestOffsets& rest, bool contacts = false);

// The clip mirrored left to right (x negated, left and right joints swapped).
std::vector<Vec3> mirrored_positions(const std::vector<Vec3>& positions);

// Every file `input` names (mtk::expand_inputs: files, folders, patterns), each read with
// mtk::read_input (its --from, --skeleton and importer options). Unreadable files and, with map=auto, skeletons no preset fits are skipped
// with a warning; with an explicit map, unmapped joints are an error. An input with no
// usable clip is an error.
Dataset load_dataset(const Registry& registry, const InputSpec& input, const DataOptions& options, Diagnostics& diagnostics,
                     std::ostream* progress);
// The same for plain paths (files, folders, patterns), read with their default options.
Dataset load_dataset(const Registry& registry, const std::vector<std::filesystem::path>& paths, const DataOptions& options,
                     Diagnostics& diagnostics, std::ostream* progress);

// A source as the split knows it. CMU trials named SS_TT (01_01.amc, 01_01.bvh,
// 60_05_scaled.bvh) are one trial in every conversion: "cmu trial SS_TT", so no conversion
// of a held-out trial is trained on. Other files: their folder and name, so a model's split
// still names the same files when the data folder is reached by another path.
std::string source_key(const std::string& path);

// Windows of one clip's features.
std::vector<Dataset::Window> clip_windows(int clip, int frames, int window, int hop);

}  // namespace mtk::vrnn
