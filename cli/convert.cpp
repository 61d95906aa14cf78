// Reading, filtering and writing, shared by `mtk convert` and `mtk filter`: one file, or a
// whole folder tree in parallel.
#include "conversion.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

namespace mtk::cli {

namespace fs = std::filesystem;

namespace {

void convert_one(Context& context, const ConvertSettings& s, const fs::path& in, const fs::path& out,
                 Diagnostics& diagnostics) {
  InputSource source = InputSource::from_file(in);
  const Importer& importer = context.registry.importer_for(source, s.from);
  const Exporter& exporter = context.registry.exporter_for(out, s.to);
  OptionValues in_options, out_options;
  route_options(s.options, &importer, &exporter, in_options, out_options);
  add_skeleton_option(s.skeleton, importer, in_options);
  Clip clip = context.registry.read(importer, source, in_options, diagnostics);
  for (const auto& [name, options] : s.filters) clip = context.registry.apply(context.registry.filter(name), std::move(clip), options, diagnostics);
  FileOutputSink sink(out);
  context.registry.write(exporter, clip, sink, out_options, diagnostics);
  sink.commit();
}

// Files under `root` that some motion importer claims by extension (or --from's).
std::vector<fs::path> motion_files(const Registry& registry, const fs::path& root, const std::string& from) {
  std::vector<std::string> extensions;
  for (const auto& r : registry.plugins()) {
    if (r.plugin->kind() != PluginKind::importer || !r.plugin->info().has_motion) continue;
    if (!from.empty() && r.plugin->info().name != from) continue;
    for (const auto& e : r.plugin->info().extensions) extensions.push_back(e);
  }
  std::vector<fs::path> out;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(root, fs::directory_options::skip_permission_denied, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (ec) break;
    if (!it->is_regular_file(ec)) continue;
    const std::string ext = lower_extension(it->path());
    if (std::find(extensions.begin(), extensions.end(), ext) != extensions.end()) out.push_back(it->path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Collects warnings of one file so parallel workers do not interleave them.
class BufferedDiagnostics : public Diagnostics {
 public:
  void warning(const std::string& message) override { lines.push_back(message); }
  std::vector<std::string> lines;
};

class ProgressBar {
 public:
  ProgressBar(std::size_t total, bool enabled) : total_(total), enabled_(enabled && isatty(STDERR_FILENO)) {}
  void update(std::size_t done, std::size_t failed) {
    if (!enabled_) return;
    constexpr int width = 30;
    int filled = total_ ? static_cast<int>(width * done / total_) : width;
    std::string bar(static_cast<std::size_t>(filled), '=');
    bar.resize(width, ' ');
    std::cerr << "\r[" << bar << "] " << done << "/" << total_ << (failed ? " (" + std::to_string(failed) + " failed)" : "") << std::flush;
  }
  void finish() {
    if (enabled_) std::cerr << "\n";
  }

 private:
  std::size_t total_;
  bool enabled_;
};

int convert_tree(Context& context, const ConvertSettings& s) {
  if (s.to.empty()) throw Error(ErrorCode::usage, "converting a folder needs --to FORMAT (exporters decide the extension)");
  const Exporter& exporter = context.registry.exporter_for(fs::path(), s.to);
  if (exporter.info().extensions.empty()) throw Error(ErrorCode::usage, "exporter " + s.to + " declares no file extension");
  const std::string extension = "." + exporter.info().extensions.front();
  const fs::path in_root(s.input), out_root(s.output);
  std::vector<fs::path> files = motion_files(context.registry, in_root, s.from);
  if (files.empty()) throw Error(ErrorCode::usage, "no motion files found under " + s.input);

  unsigned jobs = s.jobs ? s.jobs : std::max(1u, std::thread::hardware_concurrency());
  jobs = std::min<unsigned>(jobs, static_cast<unsigned>(files.size()));
  std::atomic<std::size_t> next{0}, done{0}, failed{0};
  std::mutex report;
  std::vector<std::string> failures;
  ProgressBar bar(files.size(), !context.quiet);
  auto worker = [&] {
    for (std::size_t i; (i = next++) < files.size();) {
      const fs::path& in = files[i];
      fs::path out = out_root / fs::relative(in, in_root);
      out.replace_extension(extension);
      BufferedDiagnostics diagnostics;
      std::string failure;
      try {
        std::error_code ec;
        fs::create_directories(out.parent_path(), ec);
        if (ec) throw Error(ErrorCode::io, "cannot create folder: " + ec.message(), SourceLocation{out.parent_path().string(), 0, 0});
        convert_one(context, s, in, out, diagnostics);
      } catch (const Error& e) {
        failure = e.what();
      } catch (const std::exception& e) {
        failure = in.string() + ": internal error: " + e.what();
      }
      std::lock_guard lock(report);
      if (!failure.empty()) {
        failures.push_back(failure);
        ++failed;
      }
      for (const auto& w : diagnostics.lines) context.diagnostics.warning(w);
      bar.update(++done, failed);
    }
  };
  std::vector<std::thread> threads;
  for (unsigned t = 0; t < jobs; ++t) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  bar.finish();
  std::sort(failures.begin(), failures.end());
  std::cerr << "converted " << (files.size() - failures.size()) << " of " << files.size() << " files into " << s.output << "\n";
  if (!failures.empty()) {
    std::cerr << failures.size() << " failed:\n";
    for (const auto& f : failures) std::cerr << "  " << f << "\n";
    return 2;
  }
  return 0;
}

}  // namespace

void add_conversion_options(CLI::App& app, ConvertSettings& settings) {
  app.add_option("input", settings.input, "input file, or a folder to convert recursively")->required();
  app.add_option("output", settings.output, "output file, or output folder for a folder input")->required();
  app.add_option("--skeleton", settings.skeleton, "ASF skeleton for an AMC input (default: found beside it)")->type_name("ASF");
  app.add_option("--from", settings.from, "input format (importer name), instead of the extension")->type_name("FMT");
  app.add_option("--to", settings.to, "output format (exporter name), instead of the extension")->type_name("FMT");
  app.add_option("--opt", settings.options, "plugin option KEY=VALUE (in.KEY / out.KEY to pick a side); repeatable")
      ->type_name("KEY=VALUE");
  app.add_option("--filter", settings.filter_specs, "filter NAME[:KEY=VALUE[,KEY=VALUE...]], applied in order; repeatable")
      ->type_name("FILTER");
  app.add_option("-j,--jobs", settings.jobs, "parallel conversions for a folder (default: all cores)")->type_name("N");
}

std::pair<std::string, OptionValues> parse_filter_spec(const std::string& spec) {
  std::size_t colon = spec.find(':');
  std::string name = spec.substr(0, colon);
  if (name.empty()) throw Error(ErrorCode::usage, "--filter needs a name: NAME[:KEY=VALUE,...], got '" + spec + "'");
  OptionValues options;
  if (colon != std::string::npos) {
    std::string rest = spec.substr(colon + 1);
    std::size_t start = 0;
    while (start <= rest.size()) {
      std::size_t comma = rest.find(',', start);
      if (comma == std::string::npos) comma = rest.size();
      std::string item = rest.substr(start, comma - start);
      if (!item.empty()) parse_option_assignment(item, options);
      start = comma + 1;
    }
  }
  return {name, options};
}

int run_conversion(Context& context, ConvertSettings& settings) {
  settings.filters.clear();
  for (const auto& spec : settings.filter_specs) {
    auto parsed = parse_filter_spec(spec);
    const Filter& filter = context.registry.filter(parsed.first);  // unknown names fail before any work
    Options::resolve(filter.info().options, parsed.second, "filter " + filter.info().name);
    settings.filters.push_back(std::move(parsed));
  }
  std::error_code ec;
  if (fs::is_directory(settings.input, ec)) return convert_tree(context, settings);
  convert_one(context, settings, settings.input, settings.output, context.diagnostics);
  return 0;
}

Command add_convert(CLI::App& parent, Context& context) {
  auto settings = std::make_shared<ConvertSettings>();
  CLI::App* app = parent.add_subcommand("convert", "convert a motion file (or a folder of them) to another format, optionally filtered");
  add_conversion_options(*app, *settings);
  return {app, [&context, settings] { return run_conversion(context, *settings); }};
}

}  // namespace mtk::cli
