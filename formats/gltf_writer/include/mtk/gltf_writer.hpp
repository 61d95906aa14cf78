#pragma once
// glTF 2.0 export: a joint node hierarchy with a skin, one animation (a rotation channel
// per joint, translation channels for animated translations), and by default a plain
// box-per-bone body. Y-up and metres, as the glTF spec requires.

#include <mtk/clip.hpp>
#include <mtk/io.hpp>

#include <ostream>
#include <string>
#include <string_view>

namespace mtk::gltf {

enum class Container { gltf_embedded, gltf_with_bin, glb };

struct WriteSettings {
  Container container = Container::gltf_embedded;
  bool body = true;  // false: skeleton only
  // > 0: keys reduced so every joint's world position stays within this many metres of the
  // clip's at every frame (mtk/ops/key_reduction.hpp); each channel then has its own key
  // times. 0: a key per joint per frame.
  double reduce_tolerance = 0;
};

// Joint names are written as valid UTF-8 without control characters (renamed ones warned).
void write(const Clip& clip, OutputSink& sink, const WriteSettings& settings, Diagnostics& diagnostics);

// Standard base64 (RFC 4648, padded): embedded buffers, and the viewer page's clips.
std::string base64(std::string_view bytes);

}  // namespace mtk::gltf
