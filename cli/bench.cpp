// mtk bench import FILE: import speed and memory, side by side with Assimp and the
// from_chars ceiling, in one run. Prints one JSON line.
#include "cli.hpp"
#include "tasks.hpp"

#include <baselines.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <sstream>

namespace mtk::cli {

namespace {

struct BenchImportSettings {
  std::string input;
  std::string from;
  std::string skeleton;
  std::vector<std::string> options;
  int repeat = 7;
  bool baseline = true;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

int bench_import(Context& context, const BenchImportSettings& s) {
  if (s.repeat < 1) throw Error(ErrorCode::usage, "--repeat must be at least 1");
  OptionValues options;
  std::size_t bytes = 0;
  const Importer* importer = nullptr;
  {
    InputSource probe = InputSource::from_file(s.input);
    bytes = probe.bytes().size();
    importer = &context.registry.importer_for(probe, s.from);
  }
  OptionValues unused;
  route_options(s.options, importer, nullptr, options, unused);
  add_skeleton_option(s.skeleton, *importer, options);
  CollectedDiagnostics quiet;

  // Peak memory of one import: resident growth over the import, the mapped file included.
  bench::reset_peak_rss();
  long before = bench::current_rss_bytes();
  int frames = 0, joints = 0;
  {
    InputSource source = InputSource::from_file(s.input);
    Clip clip = context.registry.read(*importer, source, options, quiet);
    frames = clip.motion.frame_count();
    joints = clip.skeleton.size();
  }
  long peak = bench::peak_rss_bytes() - before;

  const bool with_assimp = s.baseline && bench::assimp_reads_extension(s.input);
  std::string assimp_error;
  std::string text;
  if (s.baseline) text = std::string(InputSource::from_file(s.input).bytes());
  std::vector<double> ours, assimp, scan;
  std::size_t numbers = 0;
  // Interleaved, so a noisy neighbour slows all three alike.
  for (int r = 0; r < s.repeat; ++r) {
    auto start = std::chrono::steady_clock::now();
    {
      InputSource source = InputSource::from_file(s.input);
      Clip clip = context.registry.read(*importer, source, options, quiet);
    }
    ours.push_back(seconds_since(start));
    if (with_assimp && assimp_error.empty()) {
      double t = bench::assimp_read_seconds(s.input, assimp_error);
      if (t >= 0) assimp.push_back(t);
    }
    if (s.baseline) scan.push_back(bench::from_chars_scan_seconds(text, numbers));
  }
  const double mb = static_cast<double>(bytes) / 1e6;
  const double t = median(ours);
  std::ostringstream out;
  out.precision(6);
  out << "{\"bench\":\"import\",\"file\":\"" << s.input << "\",\"importer\":\"" << importer->info().name << "\",\"bytes\":" << bytes
      << ",\"frames\":" << frames << ",\"joints\":" << joints << ",\"repeats\":" << s.repeat << ",\"seconds\":" << t
      << ",\"mb_per_s\":" << mb / t << ",\"frames_per_s\":" << frames / t << ",\"peak_memory_bytes\":" << peak
      << ",\"peak_memory_per_file_byte\":" << static_cast<double>(peak) / static_cast<double>(std::max<std::size_t>(bytes, 1));
  if (!assimp.empty()) {
    double ta = median(assimp);
    out << ",\"assimp\":{\"seconds\":" << ta << ",\"mb_per_s\":" << mb / ta << "},\"speedup_vs_assimp\":" << ta / t;
  } else if (with_assimp) {
    out << ",\"assimp\":{\"error\":\"" << assimp_error << "\"}";
  }
  if (!scan.empty()) {
    double ts = median(scan);
    out << ",\"from_chars_scan\":{\"seconds\":" << ts << ",\"mb_per_s\":" << mb / ts << ",\"numbers\":" << numbers
        << "},\"share_of_scan_speed\":" << ts / t;
  }
  out << "}\n";
  std::cout << out.str();
  return 0;
}

}  // namespace

Command add_bench(CLI::App& parent, Context& context) {
  CLI::App* app = parent.add_subcommand("bench", "benchmarks (one JSON line each)");
  // `mtk bench NAME-TASK ...` runs synthesizer NAME's "bench-TASK" (mtk bench vrnn-train).
  app->require_subcommand(0, 1);
  auto synth_bench = std::make_shared<std::string>();
  app->add_option("benchmark", *synth_bench, "a synthesizer's benchmark, NAME-TASK (e.g. vrnn-train, vrnn-generate)");
  app->prefix_command();
  auto s = std::make_shared<BenchImportSettings>();
  CLI::App* import = app->add_subcommand("import", "import speed (MB/s, frames/s) and peak memory, against Assimp and a from_chars scan");
  import->add_option("input", s->input, "motion file")->required();
  import->add_option("--from", s->from, "input format (importer name)")->type_name("FMT");
  import->add_option("--skeleton", s->skeleton, "ASF skeleton for an AMC input")->type_name("ASF");
  import->add_option("--opt", s->options, "importer option KEY=VALUE; repeatable")->type_name("KEY=VALUE");
  import->add_option("--repeat", s->repeat, "timed runs (median reported)")->capture_default_str();
  import->add_flag("!--no-baseline", s->baseline, "skip the Assimp and from_chars baselines");
  return {app, [&context, s, import, synth_bench, app] {
            if (import->parsed()) return bench_import(context, *s);
            auto dash = synth_bench->find('-');
            if (synth_bench->empty() || dash == std::string::npos)
              throw Error(ErrorCode::usage, "mtk bench: name a benchmark: import, or a synthesizer's NAME-TASK such as vrnn-train");
            return run_synthesizer_task(context, synth_bench->substr(0, dash), "bench-" + synth_bench->substr(dash + 1), app->remaining());
          }};
}

}  // namespace mtk::cli
