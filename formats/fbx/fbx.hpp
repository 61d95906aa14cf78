#pragma once
// FBX 7.4 export, binary (or ASCII): the skeleton as LimbNode models with their rest transforms, one
// animation stack and layer with a curve per animated channel (Euler in each joint's
// rotation order where its channels give one, keys at the clip's frames), the frame rate,
// unit and up axis in the global settings; optionally a box per bone (the glTF exporter's
// body), skinned rigidly to the bones with the rest pose as the bind pose.

#include <mtk/clip.hpp>
#include <mtk/diagnostics.hpp>

#include <ostream>

namespace mtk::fbx {

struct WriteSettings {
  bool body = true;    // the box body and its skin; false: bones only
  bool ascii = false;  // ASCII FBX instead of binary
};

void write(const Clip& clip, std::ostream& out, Diagnostics& diagnostics, const WriteSettings& settings = {});

}  // namespace mtk::fbx
