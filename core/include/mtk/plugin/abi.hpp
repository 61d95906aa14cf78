#pragma once
// The binary entry point of a plugin library. A plugin source file says
//
//   MTK_PLUGIN(my_plugin, "1.0.0") { registry.add(std::make_shared<MyImporter>()); }
//
// and is built with mtk_add_plugin(): embedded in mtk, the macro defines
// mtk_builtin_entry_my_plugin(); as a module, it defines the exported C symbol
// mtk_plugin_entry() that the loader looks up. Both return the same descriptor.

#include <cstdint>

namespace mtk {
class Registry;
}

// Bumped whenever a header a plugin compiles against changes incompatibly.
#define MTK_PLUGIN_ABI_VERSION 9u

extern "C" {
struct MtkPluginEntry {
  std::uint32_t abi_version;  // first, so any mtk can read it whatever else changes
  const char* name;
  const char* version;
  void (*register_plugins)(mtk::Registry& registry);
};
}

#define MTK_PLUGIN_ENTRY_SYMBOL "mtk_plugin_entry"

#if defined(MTK_PLUGIN_AS_MODULE)
#define MTK_PLUGIN_ENTRY_FUNCTION(name) __attribute__((visibility("default"))) const MtkPluginEntry* mtk_plugin_entry()
#else
#define MTK_PLUGIN_ENTRY_FUNCTION(name) const MtkPluginEntry* mtk_builtin_entry_##name()
#endif

#define MTK_PLUGIN(name, version)                                                                    \
  static void mtk_register_##name(mtk::Registry& registry);                                          \
  extern "C" MTK_PLUGIN_ENTRY_FUNCTION(name) {                                                       \
    static const MtkPluginEntry entry{MTK_PLUGIN_ABI_VERSION, #name, version, &mtk_register_##name}; \
    return &entry;                                                                                   \
  }                                                                                                  \
  static void mtk_register_##name([[maybe_unused]] mtk::Registry& registry)
