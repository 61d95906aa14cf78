// libmtk's one entry point: the built-in plugins (generated list) and the outside ones.
#include <mtk/mtk.hpp>
#include <mtk/plugin/builtins.hpp>

namespace mtk {

std::vector<PluginLoadFailure> load_plugins(Registry& registry, const std::vector<std::filesystem::path>& plugin_paths) {
  register_builtin_plugins(registry);
  std::vector<PluginLoadFailure> refused;
  for (const auto& dir : plugin_search_path(plugin_paths)) {
    std::vector<PluginLoadFailure> more = registry.load(dir);
    refused.insert(refused.end(), more.begin(), more.end());
  }
  return refused;
}

}  // namespace mtk
