#pragma once
// FBX in and out.
//
// In: binary FBX 6100-7700 and ASCII, read by mtk itself (fbx_document, fbx_scene,
// fbx_curve, fbx_transform): the skeleton's models, one animation stack evaluated at the
// clip's frame rate with every transform term, brought to Y up in the file's unit.
//
// Out: FBX 7.4, binary (or ASCII): the skeleton as LimbNode models with their rest transforms, one
// animation stack and layer with a curve per animated channel (Euler in each joint's
// rotation order where its channels give one, keys at the clip's frames), the frame rate,
// unit and up axis in the global settings; optionally a box per bone (the glTF exporter's
// body), skinned rigidly to the bones with the rest pose as the bind pose.

#include <mtk/clip.hpp>
#include <mtk/diagnostics.hpp>
#include <mtk/io.hpp>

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

struct ReadSettings {
  std::string take;           // an AnimationStack by name; empty: the file's current take, else its first
  std::string unit = "auto";  // auto: the file's UnitScaleFactor
  double fps = 0;             // 0: the file's TimeMode (or CustomFrameRate)
  double max_memory_mb = 0;   // 0: the default motion budget
  int threads = 0;            // for reading and sampling the curves; 0: the thread budget
  bool bind_pose = false;     // one frame: the pose the skin was bound in, not the take
};

Clip read(const InputSource& source, const ReadSettings& settings, Diagnostics& diagnostics);

void write(const Clip& clip, std::ostream& out, Diagnostics& diagnostics, const WriteSettings& settings = {});

}  // namespace mtk::fbx
