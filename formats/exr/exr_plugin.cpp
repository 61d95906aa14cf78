// Registers the EXR animation-texture importer and exporter.
#include "exr.hpp"

#include <mtk/plugin/registry.hpp>

namespace mtk::exr {
namespace {

PluginInfo exr_info(std::vector<OptionSpec> options) {
  return PluginInfo{"exr",
                    "EXR animation texture: joints x frames, world positions (P) and local rotations (Q), skeleton in the header",
                    {"exr"},
                    std::move(options)};
}

class ExrImporter final : public Importer {
 public:
  ExrImporter() : Importer(exr_info({})) {}
  bool can_read(std::string_view head) const override { return is_exr(head); }
  Clip read(const ImportContext& context) const override { return exr::read(context.source, context.diagnostics); }
};

class ExrExporter final : public Exporter {
 public:
  ExrExporter()
      : Exporter(exr_info({
            {"pixel", OptionType::choice, "float", "pixel type: float (32-bit) or half (16-bit)", {"float", "half"}},
            {"compression", OptionType::choice, "zip", "lossless compression", {"zip", "zips", "piz", "rle", "none"}},
            {"chunks",
             OptionType::choice,
             "mtk",
             "who packs and compresses none, zips and zip chunks: mtk (in parallel, libdeflate) or openexr (zlib, one chunk after another)",
             {"mtk", "openexr"}},
        })) {}

  void write(const Clip& clip, const ExportContext& context) const override {
    WriteSettings settings;
    settings.half = context.options.get("pixel") == "half";
    settings.library_chunks = context.options.get("chunks") == "openexr";
    const std::string c = context.options.get("compression");
    settings.compression = c == "none"   ? Imf::NO_COMPRESSION
                           : c == "zips" ? Imf::ZIPS_COMPRESSION
                           : c == "piz"  ? Imf::PIZ_COMPRESSION
                           : c == "rle"  ? Imf::RLE_COMPRESSION
                                         : Imf::ZIP_COMPRESSION;
    exr::write(clip, context.sink.stream(), settings);
  }
};

}  // namespace
}  // namespace mtk::exr

MTK_PLUGIN(exr, "1.0.0") {
  registry.add(std::make_shared<mtk::exr::ExrImporter>());
  registry.add(std::make_shared<mtk::exr::ExrExporter>());
}
