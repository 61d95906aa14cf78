// Pictures: contact sheets, grids, GIF previews and training plots, read back and checked
// for what a user sees (size, where the figures are, that they are there at all).
#include "test_support.hpp"

#include <cairo.h>

#include <memory>

namespace mtk {
namespace {

namespace fs = std::filesystem;

struct Picture {
  int width = 0, height = 0;
  std::vector<std::uint32_t> pixels;  // ARGB
  bool drawn(int x, int y) const { return (pixels[static_cast<std::size_t>(y) * width + x] & 0xffffff) != 0xffffff; }
  // Drawn pixels in a rectangle, and the vertical extent they cover.
  int count(int x0, int y0, int x1, int y1) const {
    int n = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) n += drawn(x, y);
    return n;
  }
  std::pair<int, int> rows_used(int x0, int x1) const {
    int top = height, bottom = -1;
    for (int y = 0; y < height; ++y)
      for (int x = x0; x < x1; ++x)
        if (drawn(x, y)) top = std::min(top, y), bottom = std::max(bottom, y);
    return {top, bottom};
  }
};

Picture read_png(const fs::path& path) {
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> s(cairo_image_surface_create_from_png(path.c_str()),
                                                                       cairo_surface_destroy);
  EXPECT_EQ(cairo_surface_status(s.get()), CAIRO_STATUS_SUCCESS) << path;
  Picture p;
  p.width = cairo_image_surface_get_width(s.get());
  p.height = cairo_image_surface_get_height(s.get());
  const int stride = cairo_image_surface_get_stride(s.get());
  const unsigned char* data = cairo_image_surface_get_data(s.get());
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x)
      p.pixels.push_back(reinterpret_cast<const std::uint32_t*>(data + static_cast<std::ptrdiff_t>(y) * stride)[x]);
  return p;
}

TEST(Render, ARowOfFiveFiguresFillsItsCells) {
  const fs::path dir = test::temp_dir();
  auto r = test::run_mtk({"render", test::sample("01_01.amc").string(), "-o", (dir / "row.png").string(), "--size", "1000x300"});
  ASSERT_EQ(r.status, 0) << r.err;
  const Picture p = read_png(dir / "row.png");
  ASSERT_EQ(p.width, 1000);
  ASSERT_EQ(p.height, 300);
  int total = 0;
  for (int cell = 0; cell < 5; ++cell) {
    const int x0 = cell * 200, x1 = x0 + 200;
    const int n = p.count(x0, 0, x1, 300);
    EXPECT_GT(n, 800) << "cell " << cell;  // a figure, a floor line, a label
    auto [top, bottom] = p.rows_used(x0 + 20, x1 - 20);
    EXPECT_LT(top, 60) << "cell " << cell;  // the camera fits the figure to the height
    EXPECT_GT(bottom, 240) << "cell " << cell;
    total += n;
  }
  EXPECT_LT(total, 1000 * 300 / 4);  // lines on white, not a filled image
}

TEST(Render, SameInputSameBytesInEveryFormat) {
  const fs::path dir = test::temp_dir();
  for (const char* ext : {".png", ".svg", ".pdf", ".gif"}) {
    const std::string a = (dir / (std::string("a") + ext)).string(), b = (dir / (std::string("b") + ext)).string();
    ASSERT_EQ(test::run_mtk({"render", test::sample("07_01.amc").string(), "-o", a}).status, 0) << ext;
    ASSERT_EQ(test::run_mtk({"render", test::sample("07_01.amc").string(), "-o", b}).status, 0) << ext;
    const std::string bytes = test::read_file(a);
    EXPECT_GT(bytes.size(), 1000u) << ext;
    EXPECT_EQ(bytes, test::read_file(b)) << ext;
  }
  EXPECT_EQ(test::read_file(dir / "a.svg").substr(0, 5), "<?xml");
  EXPECT_EQ(test::read_file(dir / "a.pdf").substr(0, 5), "%PDF-");
}

TEST(Render, GridPutsOneClipInEachCell) {
  const fs::path dir = test::temp_dir();
  const std::string a = test::sample("01_01.amc").string(), b = test::sample("07_01.amc").string(), c = test::sample("09_06.bvh").string();
  auto r = test::run_mtk({"render", a, b, c, "-o", (dir / "grid.png").string(), "--grid", "2x2", "--size", "800x400"});
  ASSERT_EQ(r.status, 0) << r.err;
  const Picture p = read_png(dir / "grid.png");
  EXPECT_GT(p.count(0, 0, 400, 200), 500);
  EXPECT_GT(p.count(400, 0, 800, 200), 500);
  EXPECT_GT(p.count(0, 200, 400, 400), 500);
  EXPECT_EQ(p.count(400, 200, 800, 400), 0);  // three clips: the fourth cell stays empty
}

TEST(Render, AnimatedGifHasAFramePerStepAndLoops) {
  const fs::path dir = test::temp_dir();
  ASSERT_EQ(test::run_mtk({"render", test::sample("09_06.bvh").string(), "-o", (dir / "run.gif").string(), "--size", "200x200"}).status, 0);
  const std::string gif = test::read_file(dir / "run.gif");
  ASSERT_EQ(gif.substr(0, 6), "GIF89a");
  EXPECT_EQ(static_cast<unsigned char>(gif[6]) + 256 * static_cast<unsigned char>(gif[7]), 200);
  EXPECT_NE(gif.find("NETSCAPE2.0"), std::string::npos);
  // 09_06 has 145 frames at 120 fps: at most 25 fps means every 5th frame, 29 pictures.
  std::size_t controls = 0;
  for (std::size_t at = gif.find("\x21\xf9\x04"); at != std::string::npos; at = gif.find("\x21\xf9\x04", at + 1)) ++controls;
  EXPECT_EQ(controls, 29u);
}

TEST(Render, BadRequestsFailClearlyAndWriteNothing) {
  const fs::path dir = test::temp_dir();
  const std::string clip = test::sample("01_01.amc").string(), out = (dir / "out.png").string();
  auto r = test::run_mtk({"render", clip, "-o", out, "--frames", "0,5000"});
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("frame 5000 is not in the clip (frames 0-2750)"), std::string::npos) << r.err;
  r = test::run_mtk({"render", clip, "-o", out, "--view", "diagonal"});
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("side, front, top, auto"), std::string::npos) << r.err;
  r = test::run_mtk({"render", clip, clip, clip, "-o", out, "--grid", "1x2"});
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("no room for 3 clips"), std::string::npos) << r.err;
  r = test::run_mtk({"render", clip, "-o", out, "--size", "0x10"});
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("size"), std::string::npos) << r.err;
  r = test::run_mtk({"render", clip, clip, "-o", (dir / "two.gif").string()});
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("one clip per file"), std::string::npos) << r.err;
  // A clip with no frames.
  std::string empty = test::read_file(test::sample("09_06.bvh"));
  empty = empty.substr(0, empty.find("MOTION")) + "MOTION\nFrames: 0\nFrame Time: 0.0083333\n";
  test::write_file(dir / "empty.bvh", empty);
  r = test::run_mtk({"render", (dir / "empty.bvh").string(), "-o", out});
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("no frames"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(dir / "two.gif"));
}

TEST(Plot, TrainingCurvesOfARealLog) {
  const fs::path dir = test::temp_dir();
  std::string log = "epoch,loss,reconstruction,kl,kl_weight,val_loss,val_reconstruction,val_kl,frames_per_s,seconds\n";
  for (int e = 1; e <= 50; ++e) {
    const double loss = 8000.0 / e;
    log += std::to_string(e) + "," + std::to_string(loss) + "," + std::to_string(loss * 0.9) + "," + std::to_string(20.0 / e) + ",1," +
           std::to_string(loss * 1.1) + ",0,0,500000," + std::to_string(e * 0.1) + "\n";
  }
  test::write_file(dir / "train.csv", log);
  auto r = test::run_mtk({"plot", (dir / "train.csv").string(), "-o", (dir / "loss.png").string()});
  ASSERT_EQ(r.status, 0) << r.err;
  const Picture p = read_png(dir / "loss.png");
  EXPECT_EQ(p.width, 900);
  EXPECT_EQ(p.height, 600);
  EXPECT_GT(p.count(80, 20, 880, 300), 2000);   // curves and grid in the upper panel
  EXPECT_GT(p.count(80, 380, 880, 560), 1000);  // the KL panel
  test::write_file(dir / "bad.csv", "epoch,loss\n1,2\n");
  r = test::run_mtk({"plot", (dir / "bad.csv").string(), "-o", (dir / "bad.png").string()});
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("bad.csv"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("not an mtk training log"), std::string::npos) << r.err;
  test::write_file(dir / "nan.csv", log + "51,x,1,1,1,1,1,1,1,1\n");
  r = test::run_mtk({"plot", (dir / "nan.csv").string(), "-o", (dir / "bad.png").string()});
  EXPECT_NE(r.err.find("nan.csv:52"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "bad.png"));
}

}  // namespace
}  // namespace mtk
