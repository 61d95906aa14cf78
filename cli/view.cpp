// mtk view IN... [-o OUT.html] [--serve]: an animated 3D preview of clips in the browser,
// through the html exporter (one self-contained page, the clips side by side and in step).
// --serve serves that page on 127.0.0.1 at a free port until Ctrl-C.
#include "cli.hpp"
#include "conversion.hpp"

#include <httplib.h>

#include <charconv>
#include <iostream>
#include <optional>

namespace mtk::cli {

namespace {
struct ViewSettings {
  InputSpec input;
  std::string output, frames, title;
  int every = 0;
  bool serve = false;
  std::vector<std::string> filters;
};

// "START:END" (either may be left out; END not included, as in trim).
struct FrameRange {
  long long start = 0;
  std::optional<long long> end;
};

FrameRange frame_range(const std::string& text) {
  const std::size_t colon = text.find(':');
  if (colon == std::string::npos)
    throw Error(ErrorCode::usage, "--frames takes START:END (END not included; either may be left out), got '" + text + "'");
  auto number = [&](std::string_view part, const char* what) {
    long long value = 0;
    const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), value);
    if (ec != std::errc() || end != part.data() + part.size() || value < 0)
      throw Error(ErrorCode::usage, std::string("--frames: the ") + what + " frame must be a number >= 0, got '" + std::string(part) + "'");
    return value;
  };
  FrameRange range;
  const std::string_view all(text);
  if (colon > 0) range.start = number(all.substr(0, colon), "first");
  if (colon + 1 < text.size()) range.end = number(all.substr(colon + 1), "end");
  if (range.end && *range.end <= range.start) throw Error(ErrorCode::usage, "--frames " + text + " keeps no frame");
  return range;
}

// Clips of different lengths play side by side: a range past a clip's end stops at its end.
OptionValues trim_options(const FrameRange& range, const Clip& clip, const std::string& input) {
  const long long frames = clip.motion.frame_count();
  if (range.start >= frames)
    throw Error(ErrorCode::usage,
                "--frames starts at frame " + std::to_string(range.start) + ", past the " + std::to_string(frames) + " frames of " + input);
  return {{"start", std::to_string(range.start)}, {"end", std::to_string(std::min(frames, range.end.value_or(frames)))}};
}

// The page for the clips, written through the html exporter into `sink`.
void write_page(Context& context, const ViewSettings& s, OutputSink& sink) {
  const Exporter& exporter = context.registry.exporter_for(sink.path(), "html");
  OptionValues exporter_options;
  std::optional<FrameRange> range;
  if (!s.frames.empty()) range = frame_range(s.frames);
  const auto filters = resolve_filter_specs(context.registry, s.filters);
  std::vector<Clip> clips;
  for (const InputFile& file : input_files(context, s.input)) {
    OpenedInput input = open_input(context.registry, s.input, file.path, &exporter);
    Clip clip = context.registry.read(*input.importer, input.source, input.importer_options, context.diagnostics);
    exporter_options = std::move(input.exporter_options);
    if (range)
      clip = context.registry.apply(context.registry.filter("trim"), std::move(clip), trim_options(*range, clip, file.path.string()),
                                    context.diagnostics);
    for (const auto& [name, options] : filters)
      clip = context.registry.apply(context.registry.filter(name), std::move(clip), options, context.diagnostics);
    if (s.every > 1)
      clip = context.registry.apply(context.registry.filter("resample"), std::move(clip),
                                    {{"fps", std::to_string(clip.motion.frame_rate / s.every)}}, context.diagnostics);
    clips.push_back(std::move(clip));
  }
  if (!s.title.empty()) exporter_options["title"] = s.title;
  std::vector<const Clip*> all;
  for (const Clip& c : clips) all.push_back(&c);
  context.registry.write_many(exporter, all, sink, exporter_options, context.diagnostics);
}

int serve(const std::string& page, const std::string& what) {
  httplib::Server server;
  // Idle and slow clients are cut off (16 connections sending a header line every 3 s made
  // every other request wait), and more of them can wait at once than a page load needs.
  server.new_task_queue = [] { return new httplib::ThreadPool(32); };
  server.set_read_timeout(2, 0);
  server.set_write_timeout(5, 0);
  server.set_keep_alive_timeout(2);
  server.set_keep_alive_max_count(20);
  server.set_payload_max_length(64 * 1024);
  int port = 0;
  // Only this machine's own names for itself: a page another site's DNS names 127.0.0.1
  // (rebinding) must not read the clips.
  server.set_pre_routing_handler([&port](const httplib::Request& request, httplib::Response& response) {
    const std::string host = request.get_header_value("Host");
    const std::string at = ":" + std::to_string(port);
    if (host == "127.0.0.1" + at || host == "localhost" + at || host == "[::1]" + at) return httplib::Server::HandlerResponse::Unhandled;
    response.status = 403;
    response.set_content("mtk view answers requests for 127.0.0.1" + at + " or localhost" + at + " only\n", "text/plain");
    return httplib::Server::HandlerResponse::Handled;
  });
  server.Get("/", [&](const httplib::Request&, httplib::Response& response) { response.set_content(page, "text/html; charset=utf-8"); });
  port = server.bind_to_any_port("127.0.0.1");
  if (port <= 0) throw Error(ErrorCode::io, "cannot listen on 127.0.0.1 (no free port?)");
  // The address on standard output, flushed: scripts (and the tests) read it from there.
  std::cout << "http://127.0.0.1:" << port << "/" << std::endl;
  std::cerr << "mtk: serving " << what << " at http://127.0.0.1:" << port << "/ (Ctrl-C stops)\n";
  if (!server.listen_after_bind()) throw Error(ErrorCode::io, "the viewer's server on 127.0.0.1:" + std::to_string(port) + " stopped");
  return 0;
}
}  // namespace

Command add_view(CLI::App& parent, Context& context) {
  CLI::App* app =
      parent.add_subcommand("view", "an animated 3D preview of clips in the browser: one self-contained HTML page (or --serve it)");
  auto s = std::make_shared<ViewSettings>();
  app->add_option("inputs", s->input.paths, "motion files, folders or quoted patterns (several play side by side, in step)")->required();
  app->add_option("-o,--output", s->output, "the page to write, OUT.html")->type_name("OUT.html");
  app->add_flag("--serve", s->serve, "serve the page on 127.0.0.1 at a free port (printed) until Ctrl-C");
  add_input_options(*app, s->input, "importer or page option KEY=VALUE (the html exporter takes mesh=box|none); repeatable");
  app->add_option("--frames", s->frames, "only frames START:END of each clip (END not included)")->type_name("START:END");
  app->add_option("--every", s->every, "keep every N-th frame (smaller pages for long clips)")
      ->type_name("N")
      ->check(CLI::Range(1, 1 << 20));
  app->add_option("--filter", s->filters, "filter NAME[:KEY=VALUE,...] applied to every clip; repeatable")->type_name("SPEC");
  app->add_option("--title", s->title, "page title (default: the clips' names)");
  return {app, [&context, s] {
            if (s->output.empty() && !s->serve) throw Error(ErrorCode::usage, "mtk view needs -o OUT.html, --serve, or both");
            if (!s->output.empty()) {
              const std::string ext = lower_extension(s->output);
              if (ext != "html" && ext != "htm")
                throw Error(ErrorCode::usage, "mtk view writes an HTML page: name it OUT.html, not '" + s->output + "'");
            }
            // Made once in memory: the file (written through a temporary and renamed) and
            // the server get the same bytes, and a bad input leaves neither.
            MemoryOutputSink page(s->output.empty() ? "view.html" : s->output);
            write_page(context, *s, page);
            if (!s->output.empty()) {
              FileOutputSink sink(s->output);
              sink.stream() << page.text();
              sink.commit();
              if (!context.quiet) std::cerr << "mtk: wrote " << s->output << "\n";
            }
            if (!s->serve) return 0;
            return serve(page.text(), s->input.paths.size() == 1 ? s->input.paths[0] : std::to_string(s->input.paths.size()) + " inputs");
          }};
}

}  // namespace mtk::cli
