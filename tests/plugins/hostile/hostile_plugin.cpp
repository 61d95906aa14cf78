// Misbehaving plugins for the batch and signal tests: an importer that crashes the
// process (as a stack overflow in a third-party parser would) and an exporter that hangs
// half way through a write, so a test can interrupt it.
#include <mtk/plugin/registry.hpp>

#include <chrono>
#include <csignal>
#include <thread>

namespace {

class Crasher final : public mtk::Importer {
 public:
  Crasher() : Importer(mtk::PluginInfo{"crasher", "crashes on every file", {"crash"}, {}}) {}
  mtk::Clip read(const mtk::ImportContext&) const override {
    std::raise(SIGSEGV);
    return {};
  }
};

class Stalling final : public mtk::Exporter {
 public:
  Stalling() : Exporter(mtk::PluginInfo{"stalling", "writes a little, then waits a minute", {"stall"}, {}}) {}
  void write(const mtk::Clip&, const mtk::ExportContext& context) const override {
    context.sink.stream() << "partial" << std::flush;
    std::this_thread::sleep_for(std::chrono::seconds(60));
  }
};

}  // namespace

MTK_PLUGIN(hostile, "0.0.1") {
  registry.add(std::make_shared<Crasher>());
  registry.add(std::make_shared<Stalling>());
}
