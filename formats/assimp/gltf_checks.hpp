#pragma once
#include <string>
#include <string_view>

namespace mtk::assimp {

// Refuses, naming `file`, a glTF (.gltf text or .glb bytes) whose JSON nests deeper than
// mtk's bound or whose animation samplers hold the wrong number of outputs for their keys.
void check_gltf(std::string_view bytes, const std::string& file);

}  // namespace mtk::assimp
