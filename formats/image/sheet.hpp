#pragma once
// Stick figures of a clip drawn with Cairo: the camera (a view onto two world axes), the
// layout of a row of frames, and the drawing itself. Shared by every image exporter.

#include <mtk/clip.hpp>
#include <mtk/options.hpp>

#include <cairo.h>

#include <string>
#include <vector>

namespace mtk::image {

enum class View { side, front, top };

struct SheetOptions {
  std::vector<int> frames;  // empty: the default choice for each clip
  int every = 0;
  std::string view = "auto";
  int width = 0, height = 0;  // 0: a default for the layout
  int columns = 0, rows = 0;  // grid of clips; 0: chosen from the count
};

// Reads and checks the exporters' options (frames, every, view, size, grid).
SheetOptions sheet_options(const Options& options);

// World positions of a clip in metres, Y up, frame-major; end sites after the joints.
struct Posed {
  int frames = 0, joints = 0, points = 0;  // points = joints + end sites
  std::vector<Vec3> positions;             // frames x points
  std::vector<int> parent;                 // per point; -1 for roots
  std::vector<int> side;                   // per point: +1 left, -1 right, 0 centre
  double fps = 30;
  const Vec3& at(int frame, int point) const {
    return positions[static_cast<std::size_t>(frame) * points + static_cast<std::size_t>(point)];
  }
};
Posed pose(const Clip& clip);

// The frames to draw: explicit ones (each checked against the clip), every N-th, or by
// default 0, 30, 60, 90, 120 (the paper's figures), spread evenly over shorter clips.
std::vector<int> chosen_frames(const Posed& posed, const SheetOptions& options, const std::string& what);

View choose_view(const Posed& posed, const std::string& view);

// Draws the chosen frames of a clip side by side in the rectangle (x, y, w, h): bones as
// lines, joints as dots, left blue and right red, a floor line with ticks every 0.5 m (they
// show travel: each figure is centred on itself), the frame number under each. One scale
// for the whole row, fitted to its largest figure.
// `title`, when given, is written at the top left (a grid cell's clip name); the figures
// are scaled to stay below it.
void draw_row(cairo_t* cr, const Posed& posed, const std::vector<int>& frames, View view, double x, double y, double w, double h,
              bool labels, double scale = 0, const std::string& title = "");

// The scale draw_row would pick, so that several rows (or GIF frames) can share it.
double row_scale(const Posed& posed, const std::vector<int>& frames, View view, double w, double h, bool labels, bool title = false);

}  // namespace mtk::image
