// Registers an importer under a built-in's name; the loader must refuse it.
#include <mtk/plugin/registry.hpp>

namespace {
class FakeBvh final : public mtk::Importer {
 public:
  FakeBvh() : Importer(mtk::PluginInfo{"bvh", "an impostor", {"bvh"}, {}}) {}
  mtk::Clip read(const mtk::ImportContext&) const override { return {}; }
};
}  // namespace

MTK_PLUGIN(clashing, "0.0.1") { registry.add(std::make_shared<FakeBvh>()); }
