#pragma once
// libmtk (CMake target mtk::mtk, pkg-config mtk): every format, filter and synthesizer built
// into mtk, as a library. A program links it and gets what the mtk command has:
//
//   mtk::Registry registry;
//   mtk::load_plugins(registry);
//   mtk::Diagnostics diagnostics;
//   mtk::Clip clip = registry.import_file("walk.bvh", {}, {}, diagnostics);
//
// The core library (mtk::core) alone has an empty registry: it knows no format.

#include <mtk/plugin/input.hpp>
#include <mtk/plugin/registry.hpp>

#include <filesystem>
#include <vector>

namespace mtk {

// Registers every plugin built into libmtk, then loads the outside plugins found on
// plugin_search_path(plugin_paths). Outside plugins that are refused are listed in
// registry.failures() (and returned); they never stop the caller. Call once per registry.
std::vector<PluginLoadFailure> load_plugins(Registry& registry, const std::vector<std::filesystem::path>& plugin_paths = {});

}  // namespace mtk
