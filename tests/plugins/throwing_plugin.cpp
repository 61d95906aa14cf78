// Fails while registering; the loader must refuse it and keep nothing it added.
#include <mtk/plugin/registry.hpp>

#include <stdexcept>

namespace {
class Dummy final : public mtk::Exporter {
 public:
  Dummy() : Exporter(mtk::PluginInfo{"half-registered", "must not survive", {"half"}, {}}) {}
  void write(const mtk::Clip&, const mtk::ExportContext&) const override {}
};
}  // namespace

MTK_PLUGIN(throwing, "0.0.1") {
  registry.add(std::make_shared<Dummy>());
  throw std::runtime_error("cannot find my licence file");
}
