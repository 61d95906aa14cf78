#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace mtk::assimp {

// What mtk needs to know of a glTF before Assimp reads it.
struct GltfFacts {
  struct Buffer {
    std::string uri;  // empty: the .glb's BIN chunk
    std::uint64_t byte_length = 0;
  };
  std::vector<Buffer> buffers;
};

// Refuses, naming `file`, a glTF (.gltf text or .glb bytes) that Assimp would crash on or
// read differently instead of refusing: JSON nesting or a node hierarchy deeper than mtk's
// bound (or with a cycle), animation samplers with the wrong number of outputs for their
// keys, skins without inverse bind matrices, channels without a target node, a .glb buffer
// longer than its BIN chunk. The JSON is read as a stream: what is kept is a few numbers
// per node, accessor and sampler, whatever the file holds.
GltfFacts check_gltf(std::string_view bytes, const std::string& file);

}  // namespace mtk::assimp
