// mtk bench import FILE: import speed and memory, side by side with Assimp and the
// from_chars ceiling, in one run. Prints one JSON line.
// mtk bench export FILE [--to FMT]...: each exporter's speed on that clip, against the BVH
// importer's frames/s on the same clip in the same run. One JSON line per exporter.
#include "cli.hpp"
#include "tasks.hpp"

#include <mtk/signal.hpp>

#include <baselines.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <sstream>

namespace mtk::cli {

namespace {

struct BenchImportSettings {
  InputSpec input;
  int repeat = 7;
  bool baseline = true;
};

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

int bench_import(Context& context, const BenchImportSettings& s) {
  if (s.repeat < 1) throw Error(ErrorCode::usage, "--repeat must be at least 1");
  const std::string file = input_files(context, s.input, true)[0].path.string();
  OptionValues options;
  std::size_t bytes = 0;
  const Importer* importer = nullptr;
  {
    OpenedInput probe = open_input(context.registry, s.input, file);
    bytes = probe.source.bytes().size();
    importer = probe.importer;
    options = std::move(probe.importer_options);
  }
  CollectedDiagnostics quiet;

  // Peak memory of one import: resident growth over the import, the mapped file included.
  bench::reset_peak_rss();
  long before = bench::current_rss_bytes();
  int frames = 0, joints = 0;
  {
    InputSource source = InputSource::from_file(file);
    Clip clip = context.registry.read(*importer, source, options, quiet);
    frames = clip.motion.frame_count();
    joints = clip.skeleton.size();
  }
  long peak = bench::peak_rss_bytes() - before;

  const bool with_assimp = s.baseline && bench::assimp_reads_extension(file);
  std::string assimp_error;
  std::string text;
  if (s.baseline) text = std::string(InputSource::from_file(file).bytes());
  std::vector<double> ours, assimp, scan;
  std::size_t numbers = 0;
  // Interleaved, so a noisy neighbour slows all three alike.
  for (int r = 0; r < s.repeat; ++r) {
    auto start = std::chrono::steady_clock::now();
    {
      InputSource source = InputSource::from_file(file);
      Clip clip = context.registry.read(*importer, source, options, quiet);
    }
    ours.push_back(seconds_since(start));
    if (with_assimp && assimp_error.empty()) {
      double t = bench::assimp_read_seconds(file, assimp_error);
      if (t >= 0) assimp.push_back(t);
    }
    if (s.baseline) scan.push_back(bench::from_chars_scan_seconds(text, numbers));
  }
  const double mb = static_cast<double>(bytes) / 1e6;
  const double t = median(ours);
  std::ostringstream out;
  out.precision(6);
  out << "{\"bench\":\"import\",\"file\":\"" << file << "\",\"importer\":\"" << importer->info().name << "\",\"bytes\":" << bytes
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

// Where a benchmarked exporter writes: bytes are counted and dropped, so the figure is the
// exporter's own work and not the growth of a string or the speed of a disk.
class CountingSink final : public OutputSink {
 public:
  explicit CountingSink(std::filesystem::path path) : path_(std::move(path)), main_(&counter_), sibling_(&counter_) {}
  std::ostream& stream() override { return main_; }
  std::ostream& sibling(const std::filesystem::path&) override { return sibling_; }
  const std::filesystem::path& path() const override { return path_; }
  std::size_t bytes() const { return counter_.bytes; }

 private:
  struct Counter final : std::streambuf {
    std::size_t bytes = 0;
    int_type overflow(int_type c) override {
      if (!traits_type::eq_int_type(c, traits_type::eof())) ++bytes;
      return traits_type::not_eof(c);
    }
    std::streamsize xsputn(const char*, std::streamsize n) override {
      bytes += static_cast<std::size_t>(n);
      return n;
    }
  };
  std::filesystem::path path_;
  Counter counter_;
  std::ostream main_, sibling_;
};

// The baseline of bench export and bench filter: mtk's BVH importer reading the clip back
// from its BVH text, timed run by run between the pieces measured.
struct BvhBaseline {
  BvhBaseline(const Registry& registry, const Clip& clip) : registry_(registry) {
    MemoryOutputSink sink("clip.bvh");
    registry.write(registry.exporter_for("clip.bvh"), clip, sink, {}, quiet_);
    bytes = sink.text().size();
    text_ = InputSource::from_memory(sink.text(), "clip.bvh");
    importer_ = &registry.importer_for(text_);
  }
  double time_one_read() const {
    const auto start = std::chrono::steady_clock::now();
    { Clip back = registry_.read(*importer_, text_, {}, quiet_); }
    return seconds_since(start);
  }
  std::size_t bytes = 0;

 private:
  const Registry& registry_;
  mutable CollectedDiagnostics quiet_;
  InputSource text_;
  const Importer* importer_ = nullptr;
};

// Times `items` pieces `repeat` times, each run of a piece just after a baseline read of
// its own: a read per round shared by all was slowed twofold by what ran before it (the
// GIF exporter's second of work), and so flattered every piece measured against it.
// `run(k)` runs piece k and returns its seconds. Returns the medians, piece by piece.
struct InterleavedTimes {
  std::vector<double> baseline, piece;
};
template <class Run>
InterleavedTimes time_interleaved(const BvhBaseline& bvh, std::size_t items, int repeat, Run run) {
  std::vector<std::vector<double>> baselines(items), times(items);
  for (int r = 0; r < repeat; ++r)
    for (std::size_t k = 0; k < items; ++k) {
      baselines[k].push_back(bvh.time_one_read());
      times[k].push_back(run(k));
    }
  InterleavedTimes medians;
  for (std::size_t k = 0; k < items; ++k) medians.baseline.push_back(median(baselines[k])), medians.piece.push_back(median(times[k]));
  return medians;
}

struct BenchExportSettings {
  InputSpec input;  // --opt in.KEY=VALUE lands here, for the importer
  std::vector<std::string> to;
  std::vector<std::string> options;
  int repeat = 7;
};

int bench_export(Context& context, const BenchExportSettings& s) {
  if (s.repeat < 1) throw Error(ErrorCode::usage, "--repeat must be at least 1");
  // --opt in.KEY reads the clip; every other --opt is for the exporters measured.
  InputSpec reading = s.input;
  std::vector<std::string> exporter_assignments;
  reading.options.clear();
  for (const std::string& text : s.input.options) (text.rfind("in.", 0) == 0 ? reading.options : exporter_assignments).push_back(text);
  const std::string file = input_files(context, reading, true)[0].path.string();
  CollectedDiagnostics quiet;
  const Clip clip = read_input(context.registry, reading, file, quiet);
  const int frames = clip.motion.frame_count();

  std::vector<const Exporter*> exporters;
  if (s.to.empty()) {
    for (const auto& r : context.registry.plugins())
      if (r.plugin->kind() == PluginKind::exporter) exporters.push_back(static_cast<const Exporter*>(r.plugin.get()));
  } else {
    for (const std::string& name : s.to) exporters.push_back(&context.registry.exporter_for("", name));
  }

  // Each --opt goes to the exporters that declare it (pixel=half to exr only, say).
  std::vector<OptionValues> options_of(exporters.size());
  for (const std::string& text : exporter_assignments) {
    OptionValues one;
    parse_option_assignment(text, one);
    const auto& [key, value] = *one.begin();
    bool taken = false;
    for (std::size_t e = 0; e < exporters.size(); ++e) {
      if (!declares(exporters[e], canonical_option_key(key))) continue;
      options_of[e][key] = value;
      taken = true;
    }
    if (!taken) throw Error(ErrorCode::usage, "no exporter measured here takes option '" + key + "'");
  }

  const BvhBaseline bvh(context.registry, clip);
  std::vector<std::size_t> sizes(exporters.size());
  const InterleavedTimes medians = time_interleaved(bvh, exporters.size(), s.repeat, [&](std::size_t e) {
    const Exporter& exporter = *exporters[e];
    const std::string ext = exporter.info().extensions.empty() ? "out" : exporter.info().extensions.front();
    CountingSink sink("clip." + ext);
    const auto start = std::chrono::steady_clock::now();
    context.registry.write(exporter, clip, sink, options_of[e], quiet);
    const double seconds = seconds_since(start);
    sizes[e] = sink.bytes();
    return seconds;
  });
  for (std::size_t e = 0; e < exporters.size(); ++e) {
    const double base = medians.baseline[e], base_fps = frames / base, t = medians.piece[e];
    std::ostringstream out;
    out.precision(6);
    out << "{\"bench\":\"export\",\"file\":\"" << file << "\",\"exporter\":\"" << exporters[e]->info().name << "\",\"frames\":" << frames
        << ",\"joints\":" << clip.skeleton.size() << ",\"repeats\":" << s.repeat << ",\"bytes\":" << sizes[e] << ",\"seconds\":" << t
        << ",\"mb_per_s\":" << static_cast<double>(sizes[e]) / 1e6 / t << ",\"frames_per_s\":" << frames / t
        << ",\"bvh_import\":{\"bytes\":" << bvh.bytes << ",\"seconds\":" << base << ",\"frames_per_s\":" << base_fps
        << "},\"frames_per_s_vs_bvh_import\":" << (frames / t) / base_fps << "}\n";
    std::cout << out.str();
  }
  return 0;
}

struct BenchFilterSettings {
  InputSpec input;
  std::vector<std::string> filters;  // NAME[:K=V,...], each measured alone
  int repeat = 7;
};

// Each filter's speed on one clip (frames/s), against the BVH importer reading the same
// clip, interleaved run by run as bench export does.
int bench_filter(Context& context, const BenchFilterSettings& s) {
  if (s.repeat < 1) throw Error(ErrorCode::usage, "--repeat must be at least 1");
  if (s.filters.empty()) throw Error(ErrorCode::usage, "mtk bench filter needs at least one --filter NAME[:KEY=VALUE,...]");
  const std::string file = input_files(context, s.input, true)[0].path.string();
  CollectedDiagnostics quiet;
  const Clip clip = read_input(context.registry, s.input, file, quiet);
  const int frames = clip.motion.frame_count();
  const auto filters = resolve_filter_specs(context.registry, s.filters);

  const BvhBaseline bvh(context.registry, clip);
  std::vector<int> out_frames(filters.size());
  const InterleavedTimes medians = time_interleaved(bvh, filters.size(), s.repeat, [&](std::size_t k) {
    const Filter& filter = context.registry.filter(filters[k].first);
    Clip copy = clip;  // copied outside the timing
    const auto start = std::chrono::steady_clock::now();
    const Clip out = context.registry.apply(filter, std::move(copy), filters[k].second, quiet);
    const double seconds = seconds_since(start);
    out_frames[k] = out.motion.frame_count();
    return seconds;
  });
  for (std::size_t k = 0; k < filters.size(); ++k) {
    const double base = medians.baseline[k], base_fps = frames / base, t = medians.piece[k];
    std::ostringstream out;
    out.precision(6);
    out << "{\"bench\":\"filter\",\"file\":\"" << file << "\",\"filter\":\"" << s.filters[k] << "\",\"frames\":" << frames
        << ",\"joints\":" << clip.skeleton.size() << ",\"frames_out\":" << out_frames[k] << ",\"repeats\":" << s.repeat
        << ",\"seconds\":" << t << ",\"frames_per_s\":" << frames / t << ",\"bvh_import\":{\"seconds\":" << base
        << ",\"frames_per_s\":" << base_fps << "},\"frames_per_s_vs_bvh_import\":" << (frames / t) / base_fps << "}\n";
    std::cout << out.str();
  }
  return 0;
}

}  // namespace

Command add_bench(CLI::App& parent, Context& context) {
  CLI::App* app = parent.add_subcommand("bench", "benchmarks (one JSON line each)");
  // `mtk bench NAME-TASK ...` runs synthesizer NAME's "bench-TASK" (mtk bench vrnn-train).
  app->require_subcommand(0, 1);
  auto s = std::make_shared<BenchImportSettings>();
  CLI::App* import = app->add_subcommand("import", "import speed (MB/s, frames/s) and peak memory, against Assimp and a from_chars scan");
  import->add_option("input", s->input.paths, "motion file")->required()->expected(1);
  add_input_options(*import, s->input);
  import->add_option("--repeat", s->repeat, "timed runs (median reported)")->capture_default_str();
  import->add_flag("!--no-baseline", s->baseline, "skip the Assimp and from_chars baselines");
  auto x = std::make_shared<BenchExportSettings>();
  CLI::App* exp =
      app->add_subcommand("export", "each exporter's speed (MB/s, frames/s) on one clip, against the BVH importer on the same clip");
  exp->add_option("input", x->input.paths, "motion file to export")->required()->expected(1);
  add_input_options(*exp, x->input, "exporter option KEY=VALUE (in.KEY for the importer); repeatable");
  exp->add_option("--to", x->to, "exporter to measure; repeatable (default: every exporter)")->type_name("FMT");
  exp->add_option("--repeat", x->repeat, "timed runs (median reported)")->capture_default_str();
  auto f = std::make_shared<BenchFilterSettings>();
  CLI::App* filter = app->add_subcommand("filter", "each filter's speed (frames/s) on one clip, against the BVH importer on the same clip");
  filter->add_option("input", f->input.paths, "motion file to filter")->required()->expected(1);
  add_input_options(*filter, f->input);
  filter->add_option("--filter", f->filters, "filter NAME[:KEY=VALUE,...] to measure (each alone); repeatable")->type_name("SPEC");
  filter->add_option("--repeat", f->repeat, "timed runs (median reported)")->capture_default_str();
  // A synthesizer's benchmarks (its bench-* tasks) as NAME-TASK: vrnn-train, vrnn-generate.
  auto synthesizers = std::make_shared<std::vector<TaskCommand>>(add_task_commands(*app, context, "", true));
  return {app, [&context, s, import, x, exp, f, filter, synthesizers] {
            if (import->parsed()) return bench_import(context, *s);
            if (exp->parsed()) return bench_export(context, *x);
            if (filter->parsed()) return bench_filter(context, *f);
            if (const int status = run_parsed_task(context, *synthesizers); status >= 0) return status;
            throw Error(ErrorCode::usage,
                        "mtk bench: name a benchmark: import, export, filter, or a synthesizer's NAME-TASK such as vrnn-train");
          }};
}

}  // namespace mtk::cli
