// mtk as a C++ library: read any motion file, run a filter chain, write a glTF binary.
//   filter_to_glb walk.bvh walk.glb lowpass:cutoff=6 resample:fps=30
#include <mtk/mtk.hpp>

#include <iostream>

int main(int argc, char** argv) try {
  if (argc < 3) return std::cerr << "usage: filter_to_glb IN OUT.glb [FILTER[:KEY=VALUE,...]]...\n", 1;
  mtk::Registry registry;
  mtk::load_plugins(registry);
  mtk::CollectedDiagnostics diagnostics;
  mtk::Clip clip = registry.import_file(argv[1], {}, {}, diagnostics);
  for (const auto& [name, options] : mtk::resolve_filter_specs(registry, {argv + 3, argv + argc}))
    clip = registry.apply(registry.filter(name), std::move(clip), options, diagnostics);
  registry.export_file(clip, argv[2], "glb", {}, diagnostics);
  std::cout << "wrote " << argv[2] << ": " << clip.motion.frame_count() << " frames at " << clip.motion.frame_rate << " fps\n";
} catch (const mtk::Error& e) {
  return std::cerr << "filter_to_glb: " << e.what() << "\n", 1;
}
