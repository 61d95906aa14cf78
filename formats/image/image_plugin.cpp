// Image exporters: contact sheets of stick figures as PNG, SVG or PDF (one clip as a row of
// frames, several as a grid), and an animated GIF preview. `mtk render` and `mtk convert`
// reach them by extension.
#include "gif_writer.hpp"
#include "sheet.hpp"

#include <mtk/plugin/registry.hpp>
#include <mtk/render/cairo_stream.hpp>

#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <ostream>

namespace {

using namespace mtk;
using namespace mtk::image;

std::vector<OptionSpec> sheet_option_specs() {
  return {{"frames", OptionType::string, "", "frames to draw, e.g. 0,30,60,90,120 (default: those, or 5 spread over a shorter clip)"},
          {"every", OptionType::integer, "0", "draw every N-th frame instead"},
          {"view",
           OptionType::choice,
           "auto",
           "camera: side (looking along -X), front (along -Z), top, or auto (across the travel)",
           {"side", "front", "top", "auto"}},
          {"size", OptionType::string, "", "picture size WxH in pixels (default: 180 per frame x 320; grids 240x120 per clip)"},
          {"grid", OptionType::string, "", "COLSxROWS for several clips (default: as square as fits)"}};
}

enum class Vector { png, svg, pdf };

using Surface = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;
using Context = std::unique_ptr<cairo_t, decltype(&cairo_destroy)>;

void check(cairo_status_t status, const std::string& what) {
  if (status != CAIRO_STATUS_SUCCESS) throw Error(ErrorCode::io, what + ": " + cairo_status_to_string(status));
}

class SheetExporter : public Exporter {
 public:
  SheetExporter(const char* name, const char* description, Vector kind)
      : Exporter(PluginInfo{name, description, {name}, sheet_option_specs()}), kind_(kind) {}

  bool writes_many() const override { return true; }
  void write(const Clip& clip, const ExportContext& context) const override { write_many({&clip}, context); }

  void write_many(const std::vector<const Clip*>& clips, const ExportContext& context) const override {
    const SheetOptions options = sheet_options(context.options);
    std::vector<Posed> posed;
    std::vector<std::vector<int>> frames;
    for (const Clip* c : clips) {
      posed.push_back(pose(*c));
      frames.push_back(chosen_frames(posed.back(), options, c->metadata.source_path));
    }
    const int n = static_cast<int>(clips.size());
    int columns = options.columns, rows = options.rows;
    if (n > 1 && columns == 0) {
      columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
      rows = (n + columns - 1) / columns;
    }
    if (n == 1) columns = rows = 1;
    if (columns * rows < n)
      throw Error(ErrorCode::usage,
                  "a " + std::to_string(columns) + "x" + std::to_string(rows) + " grid has no room for " + std::to_string(n) + " clips");
    int width = options.width, height = options.height;
    if (width == 0) {
      width = n == 1 ? 180 * static_cast<int>(frames[0].size()) : 240 * columns;
      height = n == 1 ? 320 : 120 * rows;
    }
    std::ostream& out = context.sink.stream();
    Surface surface(nullptr, cairo_surface_destroy);
    if (kind_ == Vector::png)
      surface.reset(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width, height));
    else if (kind_ == Vector::svg)
      surface.reset(cairo_svg_surface_create_for_stream(write_to_ostream, &out, width, height));
    else {
      surface.reset(cairo_pdf_surface_create_for_stream(write_to_ostream, &out, width, height));
      // A fixed date: the same input gives the same file.
      cairo_pdf_surface_set_metadata(surface.get(), CAIRO_PDF_METADATA_CREATE_DATE, "2000-01-01T00:00:00Z");
      cairo_pdf_surface_set_metadata(surface.get(), CAIRO_PDF_METADATA_CREATOR, "mtk");
    }
    check(cairo_surface_status(surface.get()), "cannot make the picture");
    Context cr(cairo_create(surface.get()), cairo_destroy);
    cairo_set_source_rgb(cr.get(), 1, 1, 1);
    cairo_paint(cr.get());
    const double cell_w = static_cast<double>(width) / columns, cell_h = static_cast<double>(height) / rows;
    for (int i = 0; i < n; ++i) {
      const View view = choose_view(posed[static_cast<std::size_t>(i)], options.view);
      const double x = (i % columns) * cell_w, y = static_cast<double>(i / columns) * cell_h;
      const bool labels = cell_h >= 60;
      // Each cell of a grid is named after its clip's file.
      const std::string title =
          n > 1 && labels ? std::filesystem::path(clips[static_cast<std::size_t>(i)]->metadata.source_path).stem().string() : std::string();
      draw_row(cr.get(), posed[static_cast<std::size_t>(i)], frames[static_cast<std::size_t>(i)], view, x, y, cell_w, cell_h, labels, 0,
               title);
    }
    cairo_show_page(cr.get());
    cr.reset();
    cairo_surface_flush(surface.get());
    if (kind_ == Vector::png) check(cairo_surface_write_to_png_stream(surface.get(), write_to_ostream, &out), "cannot write the PNG");
    cairo_surface_finish(surface.get());
    check(cairo_surface_status(surface.get()), "cannot write the picture");
  }

 private:
  Vector kind_;
};

class GifExporter : public Exporter {
 public:
  GifExporter()
      : Exporter(PluginInfo{"gif", "animated GIF preview of a clip (stick figure, camera following the root)", {"gif"}, gif_specs()}) {}

  void write(const Clip& clip, const ExportContext& context) const override {
    SheetOptions options = sheet_options(context.options);
    const Posed posed = pose(clip);
    if (posed.frames == 0) throw Error(ErrorCode::bad_input, "the clip has no frames to draw");
    const double fps = context.options.get_number("fps");
    if (!(fps > 0 && fps <= 100)) throw Error(ErrorCode::usage, "fps must be between 0 and 100");
    // Every frame, or every step-th so the preview runs at no more than `fps`.
    if (options.frames.empty() && options.every == 0) options.every = std::max(1, static_cast<int>(std::ceil(posed.fps / fps - 1e-9)));
    const std::vector<int> frames = chosen_frames(posed, options, clip.metadata.source_path);
    const int step = options.every > 0 ? options.every : 1;
    const int width = options.width ? options.width : 360, height = options.height ? options.height : 360;
    const View view = choose_view(posed, options.view);
    double scale = 1e300;
    for (int f : frames) scale = std::min(scale, row_scale(posed, {f}, view, width, height, true));
    Surface surface(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width, height), cairo_surface_destroy);
    check(cairo_surface_status(surface.get()), "cannot make the picture");
    std::vector<std::vector<std::uint8_t>> pixels;
    for (int f : frames) {
      Context cr(cairo_create(surface.get()), cairo_destroy);
      cairo_set_source_rgb(cr.get(), 1, 1, 1);
      cairo_paint(cr.get());
      draw_row(cr.get(), posed, {f}, view, 0, 0, width, height, true, scale);
      cr.reset();
      cairo_surface_flush(surface.get());
      const unsigned char* data = cairo_image_surface_get_data(surface.get());
      const std::size_t stride = static_cast<std::size_t>(cairo_image_surface_get_stride(surface.get()));
      pixels.emplace_back(data, data + stride * static_cast<std::size_t>(height));
    }
    const int delay = std::max(2, static_cast<int>(std::lround(100.0 * step / posed.fps)));
    write_gif(context.sink.stream(), width, height, pixels, delay, static_cast<std::size_t>(cairo_image_surface_get_stride(surface.get())));
  }

 private:
  static std::vector<OptionSpec> gif_specs() {
    auto specs = sheet_option_specs();
    specs.erase(specs.end() - 1);  // no grid
    specs[0].help = "frames to show (default: all, at no more than --opt fps)";
    // GIF delays are whole hundredths of a second, up to 655.35 s: fps=1e-300 asked for
    // a 95 MB file of one frame repeated.
    specs.push_back({"fps",
                     OptionType::number,
                     "25",
                     "highest frame rate of the preview (frames are skipped to stay under it), 0.01-100",
                     {},
                     0.01,
                     100});
    return specs;
  }
};

}  // namespace

MTK_PLUGIN(image, "1.0.0") {
  registry.add(std::make_shared<SheetExporter>("png", "PNG contact sheet: stick figures of chosen frames (a row; a grid for several clips)",
                                               Vector::png));
  registry.add(std::make_shared<SheetExporter>("svg", "SVG contact sheet (vector, for papers)", Vector::svg));
  registry.add(std::make_shared<SheetExporter>("pdf", "PDF contact sheet (vector, for papers)", Vector::pdf));
  registry.add(std::make_shared<GifExporter>());
}
