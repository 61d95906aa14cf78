// mtk render IN... -o OUT.png|svg|pdf|gif: stick-figure pictures of clips through the image
// exporters: one clip as a row of frames, several as a grid, or an animated GIF.
#include "cli.hpp"

namespace mtk::cli {

namespace {
struct RenderSettings {
  InputSpec input;
  std::string output, to, frames, view, size, grid;
  int every = 0;
};
}  // namespace

Command add_render(CLI::App& parent, Context& context) {
  CLI::App* app =
      parent.add_subcommand("render", "draw clips as stick figures: a row of frames, a grid of clips (PNG, SVG, PDF), or an animated GIF");
  auto s = std::make_shared<RenderSettings>();
  app->add_option("inputs", s->input.paths, "motion files, folders or quoted patterns (several clips: a grid)")->required();
  app->add_option("-o,--output", s->output, "OUT.png, OUT.svg, OUT.pdf or OUT.gif")->required();
  app->add_option("--frames", s->frames, "frames to draw, e.g. 0,30,60,90,120")->type_name("LIST");
  app->add_option("--every", s->every, "draw every N-th frame")->type_name("N");
  app->add_option("--view", s->view, "side, front, top or auto")->type_name("VIEW");
  app->add_option("--size", s->size, "picture size in pixels")->type_name("WxH");
  app->add_option("--grid", s->grid, "grid of clips")->type_name("COLSxROWS");
  add_input_options(*app, s->input, "plugin option KEY=VALUE (in.KEY / out.KEY to pick a side); repeatable");
  app->add_option("--to", s->to, "output format (exporter name)")->type_name("FMT");
  return {app, [&context, s] {
            const Exporter& exporter = context.registry.exporter_for(s->output, s->to);
            OptionValues options;
            std::vector<Clip> clips;
            for (const InputFile& file : input_files(context, s->input)) {
              OpenedInput input = open_input(context.registry, s->input, file.path, &exporter);
              clips.push_back(context.registry.read(*input.importer, input.source, input.importer_options, context.diagnostics));
              options = std::move(input.exporter_options);
            }
            if (!s->frames.empty()) options["frames"] = s->frames;
            if (s->every) options["every"] = std::to_string(s->every);
            if (!s->view.empty()) options["view"] = s->view;
            if (!s->size.empty()) options["size"] = s->size;
            if (!s->grid.empty()) options["grid"] = s->grid;
            FileOutputSink sink(s->output);
            if (clips.size() == 1 && !exporter.writes_many()) {
              context.registry.write(exporter, clips[0], sink, options, context.diagnostics);
            } else {
              std::vector<const Clip*> all;
              for (const Clip& c : clips) all.push_back(&c);
              context.registry.write_many(exporter, all, sink, options, context.diagnostics);
            }
            sink.commit();
            return 0;
          }};
}

}  // namespace mtk::cli
