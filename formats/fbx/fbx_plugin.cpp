// Registers the "fbx" exporter.
#include "fbx.hpp"

#include <mtk/plugin/registry.hpp>

namespace mtk::fbx {
namespace {

class FbxExporter final : public Exporter {
 public:
  FbxExporter()
      : Exporter(PluginInfo{"fbx",
                            "binary FBX 7.4 for Unity, Unreal, Maya, MotionBuilder, Blender: a LimbNode skeleton and its animation curves",
                            {"fbx"},
                            {}}) {}

  void write(const Clip& clip, const ExportContext& context) const override {
    fbx::write(clip, context.sink.stream(), context.diagnostics);
  }
};

}  // namespace
}  // namespace mtk::fbx

MTK_PLUGIN(fbx, "1.0.0") { registry.add(std::make_shared<mtk::fbx::FbxExporter>()); }
