// Claims an ABI version this mtk does not speak; the loader must refuse it.
#include <mtk/plugin/registry.hpp>

static void register_nothing(mtk::Registry&) {}

extern "C" __attribute__((visibility("default"))) const MtkPluginEntry* mtk_plugin_entry() {
  static const MtkPluginEntry entry{MTK_PLUGIN_ABI_VERSION + 41, "wrong_abi", "0.0.1", &register_nothing};
  return &entry;
}
