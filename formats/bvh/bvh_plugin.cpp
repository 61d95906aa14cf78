// Registers the BVH importer and exporter.
#include "bvh.hpp"

#include <mtk/plugin/registry.hpp>
#include <mtk/threads.hpp>

#include <algorithm>
#include <thread>

namespace mtk::bvh {
namespace {

class BvhImporter final : public Importer {
 public:
  BvhImporter()
      : Importer(PluginInfo{"bvh",
                            "Biovision BVH motion capture",
                            {"bvh"},
                            {
                                {"unit", OptionType::string, "auto",
                                 "length unit of the file: m, cm, mm, in, ft, cmu ((1/0.45) in, CMU conversions), a number of metres per "
                                 "unit, or auto (guessed from the skeleton's height)"},
                                {"up", OptionType::choice, "y", "up axis of the file", {"y", "z"}},
                                {"threads", OptionType::integer, "0",
                                 "threads for the motion rows of large files (0: the thread budget: every core unless MTK_THREADS or "
                                 "convert -j says less)"},
                                {"fps", OptionType::string, "auto",
                                 "frame rate; auto: what the file's Frame Time states (a number overrides a wrong header)"},
                                max_memory_option(),
                            }}) {}

  bool can_read(std::string_view head) const override {
    if (head.substr(0, 3) == "\xEF\xBB\xBF") head.remove_prefix(3);  // UTF-8 byte-order mark
    std::size_t i = head.find_first_not_of(" \t\r\n");
    return i != std::string_view::npos && head.substr(i, 9) == "HIERARCHY";
  }

  Clip read(const ImportContext& context) const override {
    ReadSettings settings;
    settings.unit = context.options.get("unit");
    settings.up = context.options.get("up");
    settings.max_memory_mb = context.options.get_number("max_memory");
    settings.fps = frame_rate_option(context.options);
    long long threads = context.options.get_int("threads");
    if (threads < 0) throw Error(ErrorCode::usage, "threads must not be negative");
    settings.threads = threads > 0 ? static_cast<int>(std::min(threads, 64LL)) : static_cast<int>(std::min(thread_budget(), 64u));
    return bvh::read(context.source, settings, context.diagnostics);
  }
};

class BvhExporter final : public Exporter {
 public:
  BvhExporter()
      : Exporter(PluginInfo{"bvh",
                            "Biovision BVH motion capture",
                            {"bvh"},
                            {
                                {"rotation_order",
                                 OptionType::choice,
                                 "source",
                                 "rotation channel order, outermost first as BVH lists it; 'source' keeps each joint's own",
                                 {"source", "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"}},
                                {"precision", OptionType::integer, "6", "decimal places of every value (0-17)"},
                            }}) {}

  void write(const Clip& clip, const ExportContext& context) const override {
    WriteSettings settings;
    settings.rotation_order = context.options.get("rotation_order");
    long long precision = context.options.get_int("precision");
    if (precision < 0 || precision > 17) throw Error(ErrorCode::usage, "precision must be 0 to 17, got " + std::to_string(precision));
    settings.precision = static_cast<int>(precision);
    bvh::write(clip, context.sink.stream(), settings, context.diagnostics);
  }
};

}  // namespace
}  // namespace mtk::bvh

MTK_PLUGIN(bvh, "1.0.0") {
  registry.add(std::make_shared<mtk::bvh::BvhImporter>());
  registry.add(std::make_shared<mtk::bvh::BvhExporter>());
}
