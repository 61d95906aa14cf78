// Registers the "fbx" importer and exporter.
#include "fbx.hpp"
#include "fbx_document.hpp"

#include <mtk/ops/key_reduction.hpp>
#include <mtk/plugin/registry.hpp>

#include <algorithm>

namespace mtk::fbx {
namespace {

// `a` then `b`: the exporter's own options, then the shared ones.
std::vector<OptionSpec> with(std::vector<OptionSpec> a, std::vector<OptionSpec> b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

class FbxImporter final : public Importer {
 public:
  FbxImporter()
      : Importer(PluginInfo{
            "fbx",
            "FBX 6100-7700, binary or ASCII, read by mtk: the skeleton and one take, every transform term, curves as the FBX SDK "
            "evaluates them (Assimp's reading: --from assimp)",
            {"fbx"},
            {
                {"take", OptionType::string, "auto", "animation stack (take) by name; auto: the file's current take, else its first"},
                {"pose",
                 OptionType::choice,
                 "take",
                 "take: the animation; bind: one frame, the pose the skin was bound in (BindPose, else the clusters)",
                 {"take", "bind"}},
                {"fps", OptionType::string, "auto", "frame rate to sample the curves at; auto: the file's time mode"},
                {"unit", OptionType::string, "auto",
                 "length unit: m, cm, mm, in, ft, cmu, a number of metres, or auto (the file's UnitScaleFactor)"},
                {"threads", OptionType::integer, "0",
                 "threads for reading and sampling the curves (0: the thread budget: every core unless MTK_THREADS or convert -j "
                 "says less)"},
                max_memory_option(),
            }}) {}

  bool can_read(std::string_view head) const override { return looks_like_fbx(head); }

  Clip read(const ImportContext& context) const override {
    ReadSettings settings;
    settings.take = context.options.get("take");
    if (settings.take == "auto") settings.take.clear();
    settings.unit = context.options.get("unit");
    settings.bind_pose = context.options.get("pose") == "bind";
    settings.max_memory_mb = context.options.get_number("max_memory");
    const long long threads = context.options.get_int("threads");
    if (threads < 0) throw Error(ErrorCode::usage, "threads must not be negative");
    settings.threads = static_cast<int>(std::min(threads, 64LL));
    settings.fps = frame_rate_option(context.options);
    return fbx::read(context.source, settings, context.diagnostics);
  }
};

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

MTK_PLUGIN(fbx, "1.0.0") {
  registry.add(std::make_shared<mtk::fbx::FbxImporter>());
  registry.add(std::make_shared<mtk::fbx::FbxExporter>());
}
