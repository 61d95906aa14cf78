#include "plot.hpp"

#include <mtk/error.hpp>
#include <mtk/io.hpp>
#include <mtk/options.hpp>
#include <mtk/render/cairo_stream.hpp>

#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <sstream>
#include <vector>

namespace mtk::vrnn {

namespace {

struct Series {
  const char* column;
  const char* label;
  double r, g, b;
};

std::map<std::string, std::vector<double>> read_log(const std::filesystem::path& path) {
  const std::string text = read_text_file(path);
  std::istringstream in(text);
  std::string line;
  std::vector<std::string> names;
  std::map<std::string, std::vector<double>> columns;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream split(line);
    std::string cell;
    while (std::getline(split, cell, ',')) cells.push_back(cell);
    if (names.empty()) {
      names = cells;
      continue;
    }
    if (cells.size() != names.size())
      throw Error(ErrorCode::bad_input, std::to_string(cells.size()) + " values, the header names " + std::to_string(names.size()),
                  SourceLocation{path.string(), number, 0});
    for (std::size_t k = 0; k < cells.size(); ++k) {
      double v = 0;
      auto [end, ec] = std::from_chars(cells[k].data(), cells[k].data() + cells[k].size(), v);
      if (ec != std::errc() || end != cells[k].data() + cells[k].size())
        throw Error(ErrorCode::bad_input, "'" + cells[k] + "' is not a number (column " + names[k] + ")",
                    SourceLocation{path.string(), number, 0});
      columns[names[k]].push_back(v);
    }
  }
  for (const char* needed : {"epoch", "loss", "reconstruction", "kl", "val_loss"})
    if (!columns.count(needed))
      throw Error(ErrorCode::bad_input,
                  std::string("not an mtk training log: no '") + needed + "' column" + (names.empty() ? " (empty file)" : ""),
                  SourceLocation{path.string(), 1, 0});
  if (columns["epoch"].empty())
    throw Error(ErrorCode::bad_input, "the training log has no epochs yet", SourceLocation{path.string(), 0, 0});
  return columns;
}

// One panel: the series against epoch in (x, y, w, h), log scale if asked.
void panel(cairo_t* cr, const std::map<std::string, std::vector<double>>& data, const std::vector<Series>& series, bool log_scale,
           const char* y_label, double x, double y, double w, double h) {
  const std::vector<double>& epoch = data.at("epoch");
  double lo = 1e300, hi = -1e300;
  for (const auto& s : series)
    for (double v : data.at(s.column))
      if (!log_scale || v > 0) lo = std::min(lo, v), hi = std::max(hi, v);
  if (!(lo <= hi)) lo = 1, hi = 10;
  if (log_scale)
    lo = std::pow(10, std::floor(std::log10(lo))), hi = std::pow(10, std::ceil(std::log10(hi)));
  else {
    lo = std::min(lo, 0.0);
    if (hi <= lo) hi = lo + 1;
  }
  const double e0 = epoch.front(), e1 = std::max(epoch.back(), e0 + 1);
  auto px = [&](double e) { return x + (e - e0) / (e1 - e0) * w; };
  auto py = [&](double v) {
    const double t = log_scale ? (std::log10(std::max(v, lo)) - std::log10(lo)) / (std::log10(hi) - std::log10(lo)) : (v - lo) / (hi - lo);
    return y + h - t * h;
  };
  cairo_set_font_size(cr, 12);
  cairo_set_line_width(cr, 1);
  // Frame, ticks and their labels.
  cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
  cairo_rectangle(cr, x, y, w, h);
  cairo_stroke(cr);
  std::vector<double> y_ticks;
  if (log_scale)
    for (double v = lo; v <= hi * 1.0001; v *= 10) y_ticks.push_back(v);
  else {
    // Round steps (1, 2 or 5 times a power of ten).
    const double raw = (hi - lo) / 4, power = std::pow(10, std::floor(std::log10(raw)));
    const double step = raw / power <= 1 ? power : raw / power <= 2 ? 2 * power : raw / power <= 5 ? 5 * power : 10 * power;
    hi = std::ceil(hi / step) * step;
    for (double v = lo; v <= hi + step / 2; v += step) y_ticks.push_back(v);
  }
  for (double v : y_ticks) {
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, x, py(v));
    cairo_line_to(cr, x + w, py(v));
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    const std::string t = number_text(v);
    cairo_text_extents_t ext;
    cairo_text_extents(cr, t.c_str(), &ext);
    cairo_move_to(cr, x - ext.width - 8, py(v) + ext.height / 2);
    cairo_show_text(cr, t.c_str());
  }
  for (int i = 0; i <= 5; ++i) {
    const double e = e0 + (e1 - e0) * i / 5;
    const std::string t = number_text(std::round(e));
    cairo_text_extents_t ext;
    cairo_text_extents(cr, t.c_str(), &ext);
    cairo_move_to(cr, px(e) - ext.width / 2, y + h + 16);
    cairo_show_text(cr, t.c_str());
  }
  cairo_save(cr);
  cairo_move_to(cr, x - 66, y + h / 2 + 40);
  cairo_rotate(cr, -M_PI / 2);
  cairo_show_text(cr, y_label);
  cairo_restore(cr);
  // Curves and the legend.
  cairo_set_line_width(cr, 1.6);
  double legend_y = y + 18;
  for (const auto& s : series) {
    const auto& v = data.at(s.column);
    cairo_set_source_rgb(cr, s.r, s.g, s.b);
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i == 0)
        cairo_move_to(cr, px(epoch[i]), py(v[i]));
      else
        cairo_line_to(cr, px(epoch[i]), py(v[i]));
    }
    cairo_stroke(cr);
    cairo_move_to(cr, x + w - 150, legend_y);
    cairo_line_to(cr, x + w - 128, legend_y);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    cairo_move_to(cr, x + w - 122, legend_y + 4);
    cairo_show_text(cr, s.label);
    legend_y += 16;
  }
}

}  // namespace

void plot_training_log(const std::filesystem::path& log, const std::filesystem::path& output, int width, int height) {
  const std::string ext = lower_extension(output);
  if (ext != "png" && ext != "svg" && ext != "pdf")
    throw Error(ErrorCode::usage, "plots are written as .png, .svg or .pdf", SourceLocation{output.string(), 0, 0});
  const auto data = read_log(log);
  FileOutputSink sink(output);
  std::ostream& out = sink.stream();
  using Surface = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;
  Surface surface(ext == "png"   ? cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width, height)
                  : ext == "svg" ? cairo_svg_surface_create_for_stream(write_to_ostream, &out, width, height)
                                 : cairo_pdf_surface_create_for_stream(write_to_ostream, &out, width, height),
                  cairo_surface_destroy);
  if (ext == "pdf") cairo_pdf_surface_set_metadata(surface.get(), CAIRO_PDF_METADATA_CREATE_DATE, "2000-01-01T00:00:00Z");
  cairo_t* cr = cairo_create(surface.get());
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  const double left = 88, right = 20, top = 20, gap = 50, bottom = 45;
  const double plot_w = width - left - right, upper_h = (height - top - gap - bottom) * 0.62,
               lower_h = height - top - gap - bottom - upper_h;
  panel(cr, data,
        {{"loss", "loss (train)", 0.1, 0.3, 0.75},
         {"reconstruction", "reconstruction", 0.3, 0.65, 0.3},
         {"val_loss", "validation loss", 0.85, 0.3, 0.1}},
        true, "per window (log)", left, top, plot_w, upper_h);
  panel(cr, data, {{"kl", "KL (train)", 0.5, 0.2, 0.6}}, true, "KL per window (log)", left, top + upper_h + gap, plot_w, lower_h);
  cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
  cairo_set_font_size(cr, 13);
  cairo_move_to(cr, left + plot_w / 2 - 20, height - 8);
  cairo_show_text(cr, "epoch");
  cairo_show_page(cr);
  cairo_destroy(cr);
  cairo_surface_flush(surface.get());
  if (ext == "png") cairo_surface_write_to_png_stream(surface.get(), write_to_ostream, &out);
  cairo_surface_finish(surface.get());
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS)
    throw Error(ErrorCode::io, std::string("cannot draw the plot: ") + cairo_status_to_string(cairo_surface_status(surface.get())),
                SourceLocation{output.string(), 0, 0});
  surface.reset();
  sink.commit();
}

}  // namespace mtk::vrnn
