// Registers the "fbx" exporter.
#include "fbx.hpp"

#include <mtk/plugin/registry.hpp>

namespace mtk::fbx {
namespace {

class FbxExporter final : public Exporter {
 public:
  FbxExporter()
      : Exporter(PluginInfo{
            "fbx",
            "binary FBX 7.4 for Unity, Unreal, Maya, MotionBuilder, Blender: a LimbNode skeleton, its animation curves and a "
            "skinned box body",
            {"fbx"},
            {{"mesh", OptionType::choice, "box", "body to skin: a box per bone, or none (skeleton only)", {"box", "none"}},
             {"format", OptionType::choice, "binary", "binary FBX, or ascii (text, for reading and diffing)", {"binary", "ascii"}}}}) {}

  void write(const Clip& clip, const ExportContext& context) const override {
    fbx::write(clip, context.sink.stream(), context.diagnostics,
               WriteSettings{context.options.get("mesh") == "box", context.options.get("format") == "ascii"});
  }
};

}  // namespace
}  // namespace mtk::fbx

MTK_PLUGIN(fbx, "1.0.0") { registry.add(std::make_shared<mtk::fbx::FbxExporter>()); }
