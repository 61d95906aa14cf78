#include "sheet.hpp"

#include <mtk/clip_ops.hpp>
#include <mtk/detail/text_scanner.hpp>
#include <mtk/error.hpp>
#include <mtk/fk.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace mtk::image {

namespace {

int parse_int(const std::string& text, const std::string& what) {
  std::size_t used = 0;
  int v = 0;
  try {
    v = std::stoi(text, &used);
  } catch (...) {
    used = 0;
  }
  if (used != text.size() || text.empty()) throw Error(ErrorCode::usage, what + ": '" + text + "' is not a whole number");
  return v;
}

// "640x360" -> (640, 360)
std::pair<int, int> parse_pair(const std::string& text, const std::string& what, int max) {
  const auto x = text.find('x');
  if (x == std::string::npos) throw Error(ErrorCode::usage, what + " must look like AxB (got '" + text + "')");
  const int a = parse_int(text.substr(0, x), what), b = parse_int(text.substr(x + 1), what);
  if (a < 1 || b < 1 || a > max || b > max)
    throw Error(ErrorCode::usage, what + " must be between 1 and " + std::to_string(max) + " each (got '" + text + "')");
  return {a, b};
}

// World position to picture coordinates before scaling: (horizontal, up).
std::pair<double, double> project(const Vec3& p, View view) {
  switch (view) {
    case View::side:
      return {p.z(), p.y()};
    case View::front:
      return {-p.x(), p.y()};
    case View::top:
      return {p.x(), -p.z()};
  }
  return {p.z(), p.y()};
}

struct Extent {
  double width = 0, height = 0;
};

// Largest figure (bounding box in the view) over the frames, and the floor.
// Widest figure, and the height from the row's floor (its lowest point over the drawn
// frames, where draw_row puts the floor line) to the highest point: a figure in the air
// still fits.
Extent figure_extent(const Posed& posed, const std::vector<int>& frames, View view) {
  Extent e;
  double floor = 1e300, top = -1e300;
  for (int f : frames) {
    double x0 = 1e300, x1 = -1e300;
    for (int p = 0; p < posed.points; ++p) {
      auto [u, v] = project(posed.at(f, p), view);
      x0 = std::min(x0, u), x1 = std::max(x1, u), floor = std::min(floor, v), top = std::max(top, v);
    }
    e.width = std::max(e.width, x1 - x0);
  }
  e.height = frames.empty() ? 0 : top - floor;
  return e;
}

void colour(cairo_t* cr, int side, double alpha = 1) {
  if (side > 0)
    cairo_set_source_rgba(cr, 0.13, 0.35, 0.80, alpha);  // left: blue
  else if (side < 0)
    cairo_set_source_rgba(cr, 0.82, 0.18, 0.15, alpha);  // right: red
  else
    cairo_set_source_rgba(cr, 0.15, 0.15, 0.15, alpha);
}

constexpr double label_height = 18;

}  // namespace

SheetOptions sheet_options(const Options& o) {
  SheetOptions s;
  if (o.has("frames") && !o.get("frames").empty()) {
    std::stringstream list(o.get("frames"));
    std::string item;
    while (std::getline(list, item, ',')) s.frames.push_back(parse_int(item, "frames"));
    if (s.frames.empty()) throw Error(ErrorCode::usage, "frames: give frame numbers like 0,30,60");
  }
  s.every = static_cast<int>(o.get_int("every"));
  if (s.every < 0) throw Error(ErrorCode::usage, "every must not be negative");
  s.view = o.get("view");
  if (o.has("size") && !o.get("size").empty()) std::tie(s.width, s.height) = parse_pair(o.get("size"), "size", 16384);
  if (o.has("grid") && !o.get("grid").empty()) std::tie(s.columns, s.rows) = parse_pair(o.get("grid"), "grid", 1000);
  return s;
}

Posed pose(const Clip& clip) {
  Posed p;
  p.frames = clip.motion.frame_count();
  p.joints = clip.skeleton.size();
  p.fps = clip.motion.frame_rate;
  const std::vector<Vec3> joints = world_positions(clip.skeleton, clip.motion, 0, p.frames);
  const std::vector<Vec3> ends = world_end_sites(clip.skeleton, clip.motion, 0, p.frames);
  const MirrorPairs pairs = mirror_pairs(clip.skeleton);
  std::vector<int> end_owner;
  for (int j = 0; j < p.joints; ++j) {
    p.parent.push_back(clip.skeleton[j].parent);
    p.side.push_back(pairs.side[static_cast<std::size_t>(j)]);
    if (clip.skeleton[j].end_site) end_owner.push_back(j);
  }
  for (int owner : end_owner) p.parent.push_back(owner), p.side.push_back(pairs.side[static_cast<std::size_t>(owner)]);
  p.points = p.joints + static_cast<int>(end_owner.size());
  const double metres = clip.metadata.metres_per_unit;
  p.positions.resize(static_cast<std::size_t>(p.frames) * static_cast<std::size_t>(p.points));
  for (int f = 0; f < p.frames; ++f)
    for (int k = 0; k < p.points; ++k) {
      Vec3 v = k < p.joints ? joints[static_cast<std::size_t>(f) * p.joints + static_cast<std::size_t>(k)]
                            : ends[static_cast<std::size_t>(f) * end_owner.size() + static_cast<std::size_t>(k - p.joints)];
      v *= metres;
      if (clip.metadata.up == UpAxis::z) v = Vec3(v.x(), v.z(), -v.y());  // Z-up to Y-up
      p.positions[static_cast<std::size_t>(f) * p.points + static_cast<std::size_t>(k)] = v;
    }
  return p;
}

std::vector<int> chosen_frames(const Posed& posed, const SheetOptions& options, const std::string& what) {
  if (posed.frames == 0) throw Error(ErrorCode::bad_input, "the clip has no frames to draw", SourceLocation{what, 0, 0});
  std::vector<int> frames;
  if (!options.frames.empty()) {
    for (int f : options.frames)
      if (f < 0 || f >= posed.frames)
        throw Error(ErrorCode::usage,
                    "frame " + std::to_string(f) + " is not in the clip (frames 0-" + std::to_string(posed.frames - 1) + ")",
                    SourceLocation{what, 0, 0});
    return options.frames;
  }
  if (options.every > 0) {
    for (int f = 0; f < posed.frames; f += options.every) frames.push_back(f);
    return frames;
  }
  if (posed.frames > 120) return {0, 30, 60, 90, 120};
  for (int i = 0; i < 5; ++i) frames.push_back(static_cast<int>(std::lround(i * (posed.frames - 1) / 4.0)));
  frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
  return frames;
}

View choose_view(const Posed& posed, const std::string& view) {
  if (view == "side") return View::side;
  if (view == "front") return View::front;
  if (view == "top") return View::top;
  // auto: the side view that shows the travel, across the axis the root moves along most.
  double x0 = 1e300, x1 = -1e300, z0 = 1e300, z1 = -1e300;
  for (int f = 0; f < posed.frames; ++f) {
    const Vec3& r = posed.at(f, 0);
    x0 = std::min(x0, r.x()), x1 = std::max(x1, r.x()), z0 = std::min(z0, r.z()), z1 = std::max(z1, r.z());
  }
  return x1 - x0 > z1 - z0 ? View::front : View::side;
}

double row_scale(const Posed& posed, const std::vector<int>& frames, View view, double w, double h, bool labels, bool title) {
  const Extent e = figure_extent(posed, frames, view);
  const double cell = w / static_cast<double>(frames.size());
  const double usable = h - (labels ? label_height : 0) - (title ? label_height : 0) - 0.1 * h;
  const double sx = e.width > 1e-9 ? 0.9 * cell / e.width : 1e9, sy = e.height > 1e-9 ? usable / e.height : 1e9;
  const double s = std::min(sx, sy);
  return s < 1e8 ? s : 1.0;
}

void draw_row(cairo_t* cr, const Posed& posed, const std::vector<int>& frames, View view, double x, double y, double w, double h,
              bool labels, double scale, const std::string& title) {
  if (scale <= 0) scale = row_scale(posed, frames, view, w, h, labels, !title.empty());
  if (!title.empty()) {
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
    cairo_set_font_size(cr, 11);
    cairo_move_to(cr, x + 4, y + 13);
    cairo_show_text(cr, title.c_str());
  }
  const double cell = w / static_cast<double>(frames.size());
  const double floor_y = y + h - (labels ? label_height : 0) - 0.04 * h;  // where the floor is drawn
  const double line = std::max(1.0, std::min(cell, h) / 110.0);
  // The floor is the lowest point of the drawn frames.
  double floor = 1e300;
  for (int f : frames)
    for (int p = 0; p < posed.points; ++p) floor = std::min(floor, project(posed.at(f, p), view).second);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const int f = frames[i];
    const double cx = x + (static_cast<double>(i) + 0.5) * cell;
    double u0 = 1e300, u1 = -1e300;
    for (int p = 0; p < posed.points; ++p) {
      const double u = project(posed.at(f, p), view).first;
      u0 = std::min(u0, u), u1 = std::max(u1, u);
    }
    const double centre = (u0 + u1) / 2;
    auto screen = [&](const Vec3& p) {
      auto [u, v] = project(p, view);
      return std::pair{cx + (u - centre) * scale, floor_y - (v - floor) * scale};
    };
    // Floor with ticks every 0.5 m, fixed in the world: they slide as the figure travels.
    cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
    cairo_set_line_width(cr, line * 0.8);
    const double left = cx - 0.47 * cell, right = cx + 0.47 * cell;
    cairo_move_to(cr, left, floor_y);
    cairo_line_to(cr, right, floor_y);
    cairo_stroke(cr);
    if (view != View::top) {
      const double step = 0.5;
      const double first = std::ceil((centre - 0.47 * cell / scale) / step) * step;
      for (double t = first; t <= centre + 0.47 * cell / scale; t += step) {
        const double sx = cx + (t - centre) * scale;
        cairo_move_to(cr, sx, floor_y);
        cairo_line_to(cr, sx, floor_y + 3 * line);
      }
      cairo_stroke(cr);
    }
    // Bones, centre first so the limbs draw over the torso.
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    cairo_set_line_width(cr, 2 * line);
    for (int pass : {0, -1, 1})
      for (int p = 0; p < posed.points; ++p) {
        const int parent = posed.parent[static_cast<std::size_t>(p)];
        if (parent < 0 || posed.side[static_cast<std::size_t>(p)] != pass) continue;
        auto [ax, ay] = screen(posed.at(f, parent));
        auto [bx, by] = screen(posed.at(f, p));
        colour(cr, pass);
        cairo_move_to(cr, ax, ay);
        cairo_line_to(cr, bx, by);
        cairo_stroke(cr);
      }
    for (int p = 0; p < posed.joints; ++p) {
      auto [px, py] = screen(posed.at(f, p));
      colour(cr, posed.side[static_cast<std::size_t>(p)]);
      cairo_arc(cr, px, py, 2.2 * line, 0, 2 * M_PI);
      cairo_fill(cr);
    }
    if (labels) {
      char text[32];
      std::snprintf(text, sizeof text, "%d", f);
      cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
      cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
      cairo_set_font_size(cr, 12);
      cairo_text_extents_t ext;
      cairo_text_extents(cr, text, &ext);
      cairo_move_to(cr, cx - ext.width / 2 - ext.x_bearing, y + h - 4);
      cairo_show_text(cr, text);
    }
  }
}

}  // namespace mtk::image
