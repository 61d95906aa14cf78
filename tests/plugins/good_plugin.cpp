// A well-behaved outside plugin: one exporter writing the joint names, one per line.
#include <mtk/plugin/registry.hpp>

namespace {
class JointListExporter final : public mtk::Exporter {
 public:
  JointListExporter() : Exporter(mtk::PluginInfo{"joint-list", "joint names, one per line", {"joints"}, {}}) {}
  void write(const mtk::Clip& clip, const mtk::ExportContext& context) const override {
    for (const auto& j : clip.skeleton.joints) context.sink.stream() << j.name << "\n";
  }
};
}  // namespace

MTK_PLUGIN(good, "2.3.4") { registry.add(std::make_shared<JointListExporter>()); }
