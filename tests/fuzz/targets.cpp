#include "targets.hpp"

#include "gltf_checks.hpp"
#include "model_file.hpp"
#include "structure_checks.hpp"

#include <mtk/detail/nesting.hpp>

#include <mtk/plugin/builtins.hpp>
#include <mtk/plugin/registry.hpp>

#include <zlib.h>

#include <cstring>
#include <string_view>

namespace mtk::fuzz {

namespace {

const Registry& registry() {
  static const Registry* r = [] {
    auto* reg = new Registry;
    register_builtin_plugins(*reg);
    return reg;
  }();
  return *r;
}

std::string_view bytes(const std::uint8_t* data, std::size_t size) { return {reinterpret_cast<const char*>(data), size}; }

void import(const char* importer, const char* name, const std::uint8_t* data, std::size_t size, const OptionValues& options = {}) {
  const Registry& r = registry();
  CollectedDiagnostics diagnostics;
  try {
    InputSource source = InputSource::from_memory(bytes(data, size), name);
    r.read(static_cast<const Importer&>(*r.find(PluginKind::importer, importer)->plugin), source, options, diagnostics);
  } catch (const Error&) {
    // A clear refusal is the right answer to a bad file.
  }
}

void bvh(const std::uint8_t* data, std::size_t size) {
  import("bvh", "fuzz.bvh", data, size, {{ "threads", "1" }});
}
void asf(const std::uint8_t* data, std::size_t size) { import("asf", "fuzz.asf", data, size); }
// AMC needs a skeleton: the CMU subject 01 skeleton shipped in the repo.
void amc(const std::uint8_t* data, std::size_t size) {
  import("amc", "fuzz.amc", data, size, {{ "skeleton", MTK_FUZZ_SKELETON }});
}
// Joint positions: the .npy header and data, or the .npz archive around them (by content,
// whatever the name), the layout, gap filling, smoothing, the solve.
void positions(const std::uint8_t* data, std::size_t size) { import("positions", "fuzz.npy", data, size); }
// FBX through mtk's own reader (binary or ASCII by content): records, deflated arrays, the
// object graph, curves, transforms and the frame budget.
void fbx(const std::uint8_t* data, std::size_t size) {
  import("fbx", "fuzz.fbx", data, size, {{ "threads", "1" }});
  import("fbx", "fuzz.fbx", data, size, {{"threads", "1"}, { "pose", "bind" }});  // the BindPose and cluster matrices
}
// C3D: the header, the parameter records in three number formats, the frames; a clip that
// is read is written as CSV too (hostile marker names and gaps through an exporter).
void c3d(const std::uint8_t* data, std::size_t size) {
  const Registry& r = registry();
  CollectedDiagnostics diagnostics;
  try {
    InputSource source = InputSource::from_memory(bytes(data, size), "fuzz.c3d");
    const Clip clip = r.read(static_cast<const Importer&>(*r.find(PluginKind::importer, "c3d")->plugin), source, {}, diagnostics);
    MemoryOutputSink sink("fuzz.csv");
    r.write(static_cast<const Exporter&>(*r.find(PluginKind::exporter, "csv")->plugin), clip, sink, {}, diagnostics);
  } catch (const Error&) {
    // A clear refusal is the right answer to a bad file.
  }
}
// EXR animation textures: OpenEXR's header and block parsing, then mtk's layout checks.
void exr(const std::uint8_t* data, std::size_t size) { import("exr", "fuzz.exr", data, size); }
// Binary glTF through the Assimp importer, from memory: mtk's container check, Assimp's
// glTF 2 reader, then the skeleton and resampling built from whatever scene it accepts.
void glb(const std::uint8_t* data, std::size_t size) { import("assimp", "fuzz.glb", data, size); }
// Text glTF through the Assimp importer: the JSON front door mtk checks itself (nesting,
// sampler counts) before Assimp's glTF 2 reader, then the frame budget and resampling.
void gltf(const std::uint8_t* data, std::size_t size) { import("assimp", "fuzz.gltf", data, size); }
// The model's CRC-32 is recomputed first, so that mutations get past it to the header
// parser and the blob checks (a wrong checksum alone is refused at once, and tested).
void vrnn_model(const std::uint8_t* data, std::size_t size) {
  std::string input(reinterpret_cast<const char*>(data), size);
  constexpr std::size_t crc_at = 24, body_at = 28;
  if (input.size() >= body_at) {
    const auto crc = static_cast<std::uint32_t>(
        crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(input.data() + body_at), static_cast<uInt>(input.size() - body_at)));
    std::memcpy(input.data() + crc_at, &crc, sizeof crc);
  }
  try {
    vrnn::decode_model(input, "fuzz.vrnn");
  } catch (const Error&) {}
}

// The structure checks mtk runs on a file before Assimp sees it, which parse strangers'
// bytes as Assimp's tokenizers do: the first byte picks the format, the rest is the file.
void scene_checks(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return;
  const std::string_view file = bytes(data + 1, size - 1);
  try {
    switch (data[0] % 6) {
      case 0:
        assimp::check_fbx(file, "fuzz.fbx", 64e6, "--opt max_memory=MB");
        break;
      case 1:
        assimp::check_x(file, "fuzz.x", 64e6, "--opt max_memory=MB");
        break;
      case 2:
        assimp::check_b3d(file, "fuzz.b3d");
        break;
      case 3:
        assimp::check_opengex(file, "fuzz.ogex");
        break;
      case 4:
        check_element_nesting(file, "fuzz.dae");
        break;
      default:
        assimp::check_gltf(file, "fuzz.gltf");
        break;
    }
  } catch (const Error&) {}
}

}  // namespace

const std::vector<Target>& targets() {
  static const std::vector<Target> all = {{"bvh", bvh},
                                          {"asf", asf},
                                          {"amc", amc},
                                          {"vrnn_model", vrnn_model},
                                          {"exr", exr},
                                          {"glb", glb},
                                          {"gltf", gltf},
                                          {"scene_checks", scene_checks},
                                          {"positions", positions},
                                          {"fbx", fbx},
                                          {"c3d", c3d}};
  return all;
}

const Target* find_target(const std::string& name) {
  for (const auto& t : targets())
    if (name == t.name) return &t;
  return nullptr;
}

}  // namespace mtk::fuzz
