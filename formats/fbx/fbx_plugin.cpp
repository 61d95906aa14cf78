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
             {"format", OptionType::choice, "binary", "binary FBX, or ascii (text, for reading and diffing)", {"binary", "ascii"}},
             {"keys",
              OptionType::choice,
              "all",
              "all: a key per joint per frame; reduce: only the keys that keep every joint within --opt tolerance of the clip at "
              "every frame",
              {"all", "reduce"}},
             {"tolerance",
              OptionType::number,
              "0.001",
              "with keys=reduce: the largest world-position error allowed, metres",
              {},
              1e-6,
              10}}}) {}

  void write(const Clip& clip, const ExportContext& context) const override {
    WriteSettings settings{context.options.get("mesh") == "box", context.options.get("format") == "ascii"};
    if (context.options.get("keys") == "reduce") settings.reduce_tolerance = context.options.get_number("tolerance");
    fbx::write(clip, context.sink.stream(), context.diagnostics, settings);
  }
};

}  // namespace
}  // namespace mtk::fbx

MTK_PLUGIN(fbx, "1.0.0") { registry.add(std::make_shared<mtk::fbx::FbxExporter>()); }
