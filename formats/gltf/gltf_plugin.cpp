// Registers the glTF exporters: "gltf" (JSON, buffers embedded or in a .bin beside it) and
// "glb" (binary container). The extension of the output picks the container.
#include <mtk/gltf_writer.hpp>

#include <mtk/ops/key_reduction.hpp>
#include <mtk/plugin/registry.hpp>

namespace mtk::gltf {
namespace {

class GltfExporter final : public Exporter {
 public:
  GltfExporter(std::string name, std::string description, bool binary)
      : Exporter(PluginInfo{std::move(name), std::move(description), {binary ? "glb" : "gltf"}, options(binary)}), binary_(binary) {}

  static std::vector<OptionSpec> options(bool binary) {
    std::vector<OptionSpec> out{
        {"mesh", OptionType::choice, "box", "body to skin: a box per bone, or none (skeleton only)", {"box", "none"}}};
    for (OptionSpec& spec : key_reduction_options()) out.push_back(std::move(spec));
    if (!binary)
      out.push_back({"buffer",
                     OptionType::choice,
                     "embed",
                     "binary data embedded as a data URI, or in <stem>.bin beside the file",
                     {"embed", "bin"}});
    return out;
  }

  void write(const Clip& clip, const ExportContext& context) const override {
    WriteSettings settings;
    settings.body = context.options.get("mesh") == "box";
    settings.reduce_tolerance = key_reduction_tolerance(context.options);
    // The file name decides the container when it says .glb or .gltf, whatever --to said.
    const std::string ext = lower_extension(context.sink.path());
    const bool binary = ext == "glb" || (ext != "gltf" && binary_);
    if (binary) {
      settings.container = Container::glb;
    } else {
      const bool bin = context.options.has("buffer") && context.options.get("buffer") == "bin";
      settings.container = bin ? Container::gltf_with_bin : Container::gltf_embedded;
    }
    gltf::write(clip, context.sink, settings, context.diagnostics);
  }

 private:
  bool binary_;
};

}  // namespace
}  // namespace mtk::gltf

MTK_PLUGIN(gltf, "1.0.0") {
  registry.add(std::make_shared<mtk::gltf::GltfExporter>("gltf", "glTF 2.0 (JSON): skinned skeleton, animation, box body", false));
  registry.add(std::make_shared<mtk::gltf::GltfExporter>("glb", "glTF 2.0 binary (.glb): skinned skeleton, animation, box body", true));
}
