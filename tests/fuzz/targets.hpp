#pragma once
// Fuzz targets: each feeds bytes from memory through the same code path as a file
// (registry, importer, validation; the VRNN model decoder). Only an mtk::Error may come
// out; anything else (a crash, a sanitizer report, another exception) is a finding.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mtk::fuzz {

struct Target {
  const char* name;  // bvh, asf, amc, vrnn_model, exr, glb, gltf, scene_checks
  void (*run)(const std::uint8_t* data, std::size_t size);
};

const std::vector<Target>& targets();
const Target* find_target(const std::string& name);

}  // namespace mtk::fuzz
