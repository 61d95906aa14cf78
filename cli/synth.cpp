// mtk synth NAME --frames F [--count N] [--seed S] [-o OUT]: new clips from a synthesizer,
// written through the exporters (the output's extension picks the format).
#include "tasks.hpp"

#include <charconv>
#include <cstdio>
#include <optional>

namespace mtk::cli {

namespace {
struct SynthSettings {
  std::string name, output, to;
  InputSpec prime;     // the clip to continue; --opt in.KEY reads it, out.KEY writes, KEY synthesizes
  std::string target;  // the clip to arrive at after the generated frames (read as --prime is)
  int frames = 128, count = 1;
  bool view = false;
  std::uint64_t seed = 0;
  SpecFlags flags;  // the synthesizer's own options as flags
};

// name.ext -> name_007.ext
std::filesystem::path numbered(const std::filesystem::path& path, int index, int count) {
  if (count == 1) return path;
  char digits[16];
  std::snprintf(digits, sizeof digits, "_%03d", index);
  return path.parent_path() / (path.stem().string() + digits + path.extension().string());
}

int run_synth(Context& context, SynthSettings* s) {
  const Synthesizer& synthesizer = context.registry.synthesizer(s->name);
  OptionValues options, exporter_options;
  InputSpec prime_input = s->prime;
  prime_input.options.clear();
  for (const std::string& text : s->prime.options) {
    if (text.rfind("in.", 0) == 0)
      prime_input.options.push_back(text);
    else if (text.rfind("out.", 0) == 0)
      parse_option_assignment(text.substr(4), exporter_options);
    else
      parse_option_assignment(text, options);
  }
  s->flags.collect(options);
  std::filesystem::path out = s->output.empty() ? std::filesystem::path(s->name + ".bvh") : std::filesystem::path(s->output);
  const Exporter& exporter = context.registry.exporter_for(out, s->to);
  std::optional<Clip> prime, target;
  if (!prime_input.paths.empty())
    prime = read_input(context.registry, prime_input, input_files(context, prime_input, true)[0].path, context.diagnostics);
  if (!s->target.empty()) {
    if (!prime) throw Error(ErrorCode::usage, "--target needs --prime: the motion the transition starts from");
    InputSpec target_input = prime_input;
    target_input.paths = {s->target};
    target = read_input(context.registry, target_input, input_files(context, target_input, true)[0].path, context.diagnostics);
  }
  const std::filesystem::path page = std::filesystem::path(out).replace_extension(".html");
  if (s->view && page == out)
    throw Error(ErrorCode::usage, "--view writes " + page.string() + ", which is the output itself; name the clips otherwise");
  // Every file goes to its temporary as its clip is made, closed at once (a thousand clips
  // must not hold a thousand descriptors, nor 100,000 their memory), then all are renamed:
  // a failure leaves none. Sinks go last made first, so the one that made the output
  // folder removes it after the others have taken their temporaries out of it.
  struct Sinks {
    std::vector<std::unique_ptr<FileOutputSink>> all;
    ~Sinks() {
      while (!all.empty()) all.pop_back();
    }
  } sinks;
  std::vector<Clip> kept;  // for --view's page, which shows them all
  int frames_written = 0;
  context.registry.synthesize_each(
      synthesizer, s->frames, s->count, s->seed, options, context.diagnostics, prime ? &*prime : nullptr,
      [&](Clip&& clip, int i) {
        sinks.all.push_back(std::make_unique<FileOutputSink>(numbered(out, i, s->count)));
        context.registry.write(exporter, clip, *sinks.all.back(), exporter_options, context.diagnostics);
        sinks.all.back()->finish();
        frames_written = clip.motion.frame_count();
        if (s->view) {
          clip.metadata.name = numbered(out, i, s->count).filename().string();  // the page's label
          kept.push_back(std::move(clip));
        }
      },
      target ? &*target : nullptr);
  // The page is written with the clips and renamed with them: all or nothing.
  if (s->view) {
    sinks.all.push_back(std::make_unique<FileOutputSink>(page));
    std::vector<const Clip*> all;
    for (const Clip& clip : kept) all.push_back(&clip);
    context.registry.write_many(context.registry.exporter_for(page, "html"), all, *sinks.all.back(), {}, context.diagnostics);
    sinks.all.back()->finish();
  }
  for (auto& sink : sinks.all) sink->commit();
  if (!context.quiet)
    std::cerr << "mtk: wrote " << s->count << (s->count == 1 ? " clip" : " clips") << " of " << frames_written << " frames"
              << (prime && frames_written != s->frames ? " (" + std::to_string(s->frames) + " generated after the primed clip)" : "")
              << " to " << (s->count == 1 ? out.string() : numbered(out, 0, s->count).string() + " ...")
              << (s->view ? " and " + page.string() : "") << "\n";
  return 0;
}

}  // namespace

Command add_synth(CLI::App& parent, Context& context) {
  CLI::App* app =
      parent.add_subcommand("synth", "generate new motion: mtk synth vrnn --frames 128 [--count N] [-o OUT.bvh] (mtk synth vrnn --help)");
  app->require_subcommand(1);
  // One subcommand per synthesizer, with its own options as flags beside the common ones.
  auto all = std::make_shared<std::vector<std::pair<CLI::App*, std::shared_ptr<SynthSettings>>>>();
  for (const auto& record : context.registry.plugins()) {
    if (record.plugin->kind() != PluginKind::synthesizer) continue;
    auto s = std::make_shared<SynthSettings>();
    s->name = record.plugin->info().name;
    CLI::App* sub = app->add_subcommand(s->name, record.plugin->info().description);
    sub->add_option("--frames", s->frames, "frames per clip")->capture_default_str()->check(CLI::Range(1, 1 << 24));
    sub->add_option("--count", s->count, "number of clips (files NAME_000.EXT ...)")->capture_default_str()->check(CLI::Range(1, 100000));
    // Read exactly: CLI11 saturated 2^64 to 2^64-1 without a word.
    sub->add_option_function<std::string>(
           "--seed",
           [s](const std::string& text) {
             std::uint64_t value = 0;
             const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
             if (ec != std::errc() || end != text.data() + text.size() || text.empty())
               throw CLI::ValidationError("--seed", "a whole number from 0 to 2^64-1 (18446744073709551615), got '" + text + "'");
             s->seed = value;
           },
           "random seed, 0 to 2^64-1 (same seed, same files)")
        ->default_str("0")
        ->type_name("UINT");
    sub->add_option("-o,--output", s->output, "output file (default: NAME.bvh here; its folder is made if missing)")->type_name("OUT");
    sub->add_option("--to", s->to, "output format (exporter name)")->type_name("FMT");
    sub->add_option("--prime", s->prime.paths,
                    "continue this clip (motion completion): its frames start the output, --keep-prime=false drops them")
        ->type_name("FILE")
        ->expected(1);
    sub->add_option("--target", s->target,
                    "in-betweening: after --prime, arrive at this clip's first frame at frame FRAMES+1 (two or more frames: also "
                    "at its velocity); read as --prime is")
        ->type_name("FILE");
    add_input_options(*sub, s->prime,
                      "synthesizer option KEY=VALUE (in.KEY for the primed clip's importer, out.KEY for the exporter); repeatable");
    sub->add_flag("--view", s->view, "also write OUT.html beside the clips: a 3D page that plays them all (as mtk view)");
    s->flags.add(*sub, record.plugin->info().options);
    all->push_back({sub, s});
  }
  return {app, [&context, all] {
            for (auto& [sub, s] : *all)
              if (sub->parsed()) return run_synth(context, s.get());
            return 1;
          }};
}

}  // namespace mtk::cli
