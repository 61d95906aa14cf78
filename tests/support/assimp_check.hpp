#pragma once
// Reads a file with Assimp (the peer importer) and compares its animation with an mtk clip.

#include <mtk/clip.hpp>

#include <filesystem>
#include <string>

namespace mtk::test {

struct AssimpComparison {
  bool read = false;
  std::string error;  // Assimp's message when it cannot read the file
  int frames = 0;     // keys in Assimp's animation
  int joints_compared = 0;
  double max_error = 0;  // worst world-position distance, in the clip's units
  std::string worst;     // "joint @ frame"
};

// World joint positions Assimp computes from its node tree and animation keys, against
// mtk's FK of `clip`, joint by joint (matched by name), on every `frame_step`-th frame.
AssimpComparison compare_with_assimp(const std::filesystem::path& file, const Clip& clip, int frame_step = 1);

// The same at times rather than key indices, for clips resampled from keys: frame f is
// `first key + f / clip frame rate`, where Assimp's keys are interpolated here (positions
// and scales linearly, rotations by slerp) and composed as full 4x4 matrices, scale and all.
AssimpComparison compare_with_assimp_at_frame_times(const std::filesystem::path& file, const Clip& clip, int frame_step = 1);

}  // namespace mtk::test
