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
  // > 0: keys reduced so every joint's world position stays within this many metres of the
  // clip's at every frame, the curves' linear Euler interpolation taken into account
  // (mtk/ops/key_reduction.hpp); a joint's three curves share their key times. 0: a key
  // per frame.
  double reduce_tolerance = 0;
};

void write(const Clip& clip, std::ostream& out, Diagnostics& diagnostics, const WriteSettings& settings = {});

}  // namespace mtk::fbx
