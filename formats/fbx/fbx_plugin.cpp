// Registers the "fbx" exporter.
#include "fbx.hpp"

#include <mtk/ops/key_reduction.hpp>
#include <mtk/plugin/registry.hpp>

namespace mtk::fbx {
namespace {

// `a` then `b`: the exporter's own options, then the shared ones.
std::vector<OptionSpec> with(std::vector<OptionSpec> a, std::vector<OptionSpec> b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

class FbxExporter final : public Exporter {
 public:
  FbxExporter()
      : Exporter(PluginInfo{
            "fbx",
            "binary FBX 7.4 for Unity, Unreal, Maya, MotionBuilder, Blender: a LimbNode skeleton, its animation curves and a "
            "skinned box body",
            {"fbx"},
            with({{"mesh", OptionType::choice, "box", "body to skin: a box per bone, or none (skeleton only)", {"box", "none"}},
                  {"format", OptionType::choice, "binary", "binary FBX, or ascii (text, for reading and diffing)", {"binary", "ascii"}}},
                 key_reduction_options())}) {}

  void write(const Clip& clip, const ExportContext& context) const override {
    WriteSettings settings{context.options.get("mesh") == "box", context.options.get("format") == "ascii"};
    settings.reduce_tolerance = key_reduction_tolerance(context.options);
    fbx::write(clip, context.sink.stream(), context.diagnostics, settings);
  }
};

}  // namespace
}  // namespace mtk::fbx

MTK_PLUGIN(fbx, "1.0.0") { registry.add(std::make_shared<mtk::fbx::FbxExporter>()); }
