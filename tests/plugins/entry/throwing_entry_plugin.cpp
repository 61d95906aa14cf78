// An entry function written by hand that throws before returning its descriptor: the loader
// must refuse it by name, not end the process (std::terminate, exit 134).
#include <mtk/plugin/abi.hpp>

#include <stdexcept>

extern "C" __attribute__((visibility("default"))) const MtkPluginEntry* mtk_plugin_entry() {
  throw std::runtime_error("the entry point itself failed");
}
