#pragma once
// Assimp scenes to clips: the skeleton is the node hierarchy the animation drives (its
// animated nodes and mesh bones, joined at their lowest common ancestor), and the keys are
// resampled to frames.

#include <mtk/clip.hpp>
#include <mtk/io.hpp>

#include <filesystem>
#include <optional>
#include <string>

namespace mtk::assimp {

struct ReadSettings {
  std::string animation = "0";  // index or name
  std::optional<double> fps;    // none: the source's key spacing when regular, else 30
  std::string unit = "auto";    // auto: the file's unit when it states one, else guessed
  std::string up = "auto";      // auto: the file's up axis when it states one, else y
  double max_memory_mb = 0;     // what the frames may take; 0: motion_budget_bytes' default
  // The folder whose files (and below) a scene's references may read; none: the input's.
  std::optional<std::filesystem::path> external_root;
};

Clip read(const InputSource& source, const ReadSettings& settings, Diagnostics& diagnostics);

// The extensions the plugin claims (formats that can carry skeletal animation); any other
// file Assimp reads works with --from assimp.
const std::vector<std::string>& animated_extensions();

}  // namespace mtk::assimp
