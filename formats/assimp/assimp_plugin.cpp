// Registers the Assimp importer: every animated format Assimp reads that mtk has no
// importer of its own for.
#include "assimp_reader.hpp"

#include <mtk/plugin/registry.hpp>

#include <charconv>

namespace mtk::assimp {
namespace {

class AssimpImporter final : public Importer {
 public:
  AssimpImporter()
      : Importer(PluginInfo{
            "assimp",
            "animated skeletons from COLLADA, glTF/GLB, X, MD5, ... through Assimp (any Assimp format, FBX too, with --from assimp)",
            animated_extensions(),
            {
                {"animation", OptionType::string, "0", "which animation of the file: its index or its name"},
                {"fps", OptionType::string, "auto",
                 "frame rate to resample keys at; auto: the source's key spacing when it is regular, else 30"},
                {"unit", OptionType::string, "auto",
                 "length unit: m, cm, mm, in, ft, cmu, a number of metres, or auto (FBX's stated unit, metres for glTF, else guessed)"},
                {"up", OptionType::choice, "auto", "up axis: auto (FBX's stated axis, else y), y or z", {"auto", "y", "z"}},
                max_memory_option(),
                {"external_root", OptionType::path, "",
                 "folder whose files (and those below it) the file's references may read, such as a .gltf's buffers (default: the "
                 "input's own folder; references outside it, and anything but regular files, are refused)"},
            }}) {}

  Clip read(const ImportContext& context) const override {
    ReadSettings settings;
    settings.animation = context.options.get("animation");
    const std::string fps = context.options.get("fps");
    if (fps != "auto") {
      double value = 0;
      auto [end, ec] = std::from_chars(fps.data(), fps.data() + fps.size(), value);
      if (ec != std::errc() || end != fps.data() + fps.size() || !(value > 0) || value > 1000)
        throw Error(ErrorCode::usage, "fps must be auto or a frame rate in (0, 1000], got '" + fps + "'");
      settings.fps = value;
    }
    settings.unit = context.options.get("unit");
    settings.up = context.options.get("up");
    settings.max_memory_mb = context.options.get_number("max_memory");
    if (context.options.has("external_root")) settings.external_root = context.options.get("external_root");
    return assimp::read(context.source, settings, context.diagnostics);
  }
};

}  // namespace
}  // namespace mtk::assimp

MTK_PLUGIN(assimp, "1.0.0") { registry.add(std::make_shared<mtk::assimp::AssimpImporter>()); }
