// mtk view in a real browser: Debian's chromium, headless, without a network (its own
// namespace), opens the pages mtk writes; the tests read the page's ready flag, take
// screenshots at frames chosen through the page's URL, and read chromium's network log.
#include "test_support.hpp"

#include <arpa/inet.h>
#include <cairo.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <csignal>
#include <cstdio>
#include <regex>
#include <thread>

namespace mtk {
namespace {

namespace fs = std::filesystem;

#define REQUIRE_CHROMIUM()                                                                                       \
  do {                                                                                                           \
    if (!test::have_tool("chromium")) GTEST_SKIP() << "chromium is not installed (scripts/test.sh installs it)"; \
  } while (0)

// Runs chromium headless on a page, with a fresh profile, WebGL on SwiftShader (no GPU
// here) and no network: in a network namespace of its own when the machine allows one.
// `what` is --dump-dom or --screenshot=PATH. The network log goes to `net_log` if given.
test::RunResult browse(const fs::path& page, const std::string& query, const std::string& what, const fs::path& net_log = {}) {
  static const bool isolated = std::system("unshare -n true >/dev/null 2>&1") == 0;
  const fs::path profile = test::temp_dir();
  std::string command =
      std::string(isolated ? "unshare -n " : "") + "timeout 120 chromium --headless --no-sandbox --use-angle=swiftshader " +
      "--enable-unsafe-swiftshader --user-data-dir=" + test::quote(profile.string()) +
      " --window-size=960,600 --hide-scrollbars --no-first-run --disable-background-networking --disable-component-update " +
      "--virtual-time-budget=30000 ";
  if (!net_log.empty()) command += "--log-net-log=" + test::quote(net_log.string()) + " --net-log-capture-mode=Everything ";
  command += what + " " + test::quote("file://" + fs::absolute(page).string() + query);
  return test::run_command(command);
}

struct Picture {
  int width = 0, height = 0;
  std::vector<std::uint32_t> pixels;  // ARGB
  std::uint32_t at(int x, int y) const {
    return pixels[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)];
  }
};

Picture read_png(const fs::path& path) {
  cairo_surface_t* surface = cairo_image_surface_create_from_png(path.c_str());
  Picture p;
  if (cairo_surface_status(surface) == CAIRO_STATUS_SUCCESS) {
    cairo_surface_flush(surface);
    p.width = cairo_image_surface_get_width(surface);
    p.height = cairo_image_surface_get_height(surface);
    const int stride = cairo_image_surface_get_stride(surface);
    const unsigned char* data = cairo_image_surface_get_data(surface);
    for (int y = 0; y < p.height; ++y)
      for (int x = 0; x < p.width; ++x) {
        std::uint32_t v;
        std::memcpy(&v, data + y * stride + 4 * x, 4);
        p.pixels.push_back(v);
      }
  }
  cairo_surface_destroy(surface);
  return p;
}

// Pixels of the figure's colours (left blue, right red, as mtk render) in [x0, x1) x [y0, y1).
int figure_pixels(const Picture& p, int x0, int x1, int y0, int y1) {
  int n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const std::uint32_t v = p.at(x, y);
      const int r = (v >> 16) & 255, g = (v >> 8) & 255, b = v & 255;
      if ((r - g > 70 && r - b > 70) || (b - r > 70 && b - g > 40)) ++n;
    }
  return n;
}

// Figures in a picture: runs of columns holding figure pixels, split at gaps of more than
// 12 columns; each with its pixel count and the box they fill.
struct Blob {
  int pixels = 0, left = 0, right = 0, top = 1 << 20, bottom = 0;
};
std::vector<Blob> figures_in(const Picture& p) {
  std::vector<Blob> blobs;
  int gap = 1 << 20;
  for (int x = 0; x < p.width; ++x) {
    int n = 0, top = 1 << 20, bottom = 0;
    for (int y = 0; y < 550; ++y)
      if (figure_pixels(p, x, x + 1, y, y + 1)) ++n, top = std::min(top, y), bottom = std::max(bottom, y);
    if (n == 0) {
      ++gap;
      continue;
    }
    if (gap > 12) blobs.push_back(Blob{0, x, x, top, bottom});
    gap = 0;
    Blob& b = blobs.back();
    b.pixels += n, b.right = x, b.top = std::min(b.top, top), b.bottom = std::max(b.bottom, bottom);
  }
  return blobs;
}

Picture screenshot(const fs::path& page, int frame, const std::string& name) {
  const fs::path png = page.parent_path() / name;
  const auto r = browse(page, "?frame=" + std::to_string(frame), "--screenshot=" + test::quote(png.string()));
  EXPECT_TRUE(fs::exists(png)) << r.err;
  Picture p = read_png(png);
  EXPECT_EQ(p.width, 960);
  EXPECT_EQ(p.height, 600);
  return p;
}

fs::path write_view(const std::vector<std::string>& inputs, const fs::path& page, std::vector<std::string> extra = {}) {
  std::vector<std::string> args{"view"};
  args.insert(args.end(), inputs.begin(), inputs.end());
  args.insert(args.end(), {"-o", page.string()});
  args.insert(args.end(), extra.begin(), extra.end());
  const auto r = test::run_mtk(args);
  EXPECT_EQ(r.status, 0) << r.err;
  return page;
}

// The page's own network requests in chromium's log: requests made on behalf of a file://
// document (chromium's own update and time checks are on behalf of no document).
int page_requests(const fs::path& net_log) {
  const auto log = nlohmann::json::parse(test::read_file(net_log));
  const int start_job = log.at("constants").at("logEventTypes").at("URL_REQUEST_START_JOB").get<int>();
  int n = 0;
  for (const auto& event : log.at("events")) {
    if (event.at("type").get<int>() != start_job || !event.contains("params")) continue;
    const auto& params = event.at("params");
    const std::string key = params.value("network_isolation_key", "");
    const std::string url = params.value("url", "");
    if (key.find("file://") != std::string::npos && url.rfind("file:", 0) != 0) ++n;
  }
  return n;
}

TEST(View, ACmuClipIsDrawnAndMovesBetweenFramesWithoutTheNetwork) {
  REQUIRE_CHROMIUM();
  const fs::path dir = test::temp_dir();
  const fs::path page = write_view({test::sample("01_01.amc").string()}, dir / "walk.html");

  // The page says it is ready, at the frame asked for, with no error.
  const fs::path net_log = dir / "net.json";
  const auto dom = browse(page, "?frame=120", "--dump-dom", net_log);
  EXPECT_NE(dom.out.find("data-ready=\"true\""), std::string::npos) << dom.out.substr(0, 600) << dom.err;
  EXPECT_NE(dom.out.find("data-frame=\"120\""), std::string::npos) << dom.out.substr(0, 600);
  EXPECT_EQ(dom.out.find("data-error"), std::string::npos) << dom.out.substr(0, 600);
  EXPECT_NE(dom.out.find("frame 120 / 2750"), std::string::npos) << "the clock shows the frame and the clip's last frame";
  EXPECT_EQ(page_requests(net_log), 0);

  const Picture first = screenshot(page, 0, "frame0.png");
  const Picture later = screenshot(page, 1200, "frame1200.png");
  ASSERT_FALSE(first.pixels.empty());
  ASSERT_FALSE(later.pixels.empty());
  // The figure is drawn where the camera frames it: in the middle of the stage (above
  // the control bar), not cut off at its edges.
  const int all = figure_pixels(first, 0, 960, 0, 550);
  const int middle = figure_pixels(first, 240, 720, 60, 500);
  EXPECT_GT(middle, 400) << "too few figure pixels at frame 0";
  EXPECT_GT(middle, 0.95 * all);
  EXPECT_GT(figure_pixels(later, 0, 960, 0, 550), 400) << "too few figure pixels at frame 1200";
  int changed = 0;
  for (std::size_t i = 0; i < first.pixels.size(); ++i) changed += first.pixels[i] != later.pixels[i];
  EXPECT_GT(changed, 500) << "frames 0 and 1200 look the same";
  // For docs/viewing.md: the viewer as the test saw it.
  fs::create_directories(fs::path(MTK_TEST_OUTPUT));
  fs::copy_file(dir / "frame1200.png", fs::path(MTK_TEST_OUTPUT) / "viewer.png", fs::copy_options::overwrite_existing);
}

TEST(View, TwoClipsSideBySideBothDraw) {
  REQUIRE_CHROMIUM();
  const fs::path dir = test::temp_dir();
  const fs::path page =
      write_view({test::sample("01_01.amc").string(), test::sample("09_06.bvh").string()}, dir / "two.html", {"--frames", "0:240"});
  const auto dom = browse(page, "?frame=60", "--dump-dom");
  EXPECT_NE(dom.out.find("data-ready=\"true\""), std::string::npos) << dom.err;
  EXPECT_NE(dom.out.find("01_01.amc, 09_06.bvh - mtk view"), std::string::npos) << "the title names both clips";
  const Picture p = screenshot(page, 60, "two.png");
  ASSERT_FALSE(p.pixels.empty());
  const auto blobs = figures_in(p);
  ASSERT_EQ(blobs.size(), 2u) << "two figures side by side";
  for (const Blob& b : blobs) EXPECT_GT(b.pixels, 250) << "the figure at x " << b.left << "-" << b.right;
}

// Whatever mtk reads plays: the same clip through BVH, an EXR animation texture and a glb
// read back through Assimp, side by side, each drawn upright.
TEST(View, ClipsFromEveryReaderDrawSideBySide) {
  REQUIRE_CHROMIUM();
  const fs::path dir = test::temp_dir();
  const Clip clip = test::import_path(test::sample("09_06.bvh"));
  const fs::path exr = test::export_path(clip, dir / "dance.exr");
  const fs::path glb = test::export_path(clip, dir / "dance.glb");
  const fs::path page = write_view({test::sample("09_06.bvh").string(), exr.string(), glb.string()}, dir / "three.html");
  const auto dom = browse(page, "?frame=30", "--dump-dom");
  EXPECT_NE(dom.out.find("data-ready=\"true\""), std::string::npos) << dom.out.substr(0, 600) << dom.err;
  const Picture p = screenshot(page, 30, "three.png");
  ASSERT_FALSE(p.pixels.empty());
  const auto blobs = figures_in(p);
  ASSERT_EQ(blobs.size(), 3u) << "three figures side by side";
  for (const Blob& b : blobs) {
    EXPECT_GT(b.pixels, 300);
    EXPECT_GT(b.bottom - b.top, 80) << "a figure at x " << b.left << "-" << b.right << " does not stand";
    EXPECT_GT(b.bottom - b.top, 0.5 * (b.right - b.left)) << "a figure at x " << b.left << "-" << b.right << " lies on its side";
  }
}

// Markers alone (a C3D capture, no skeleton) play too: a sphere per marker, coloured by
// side, that moves from frame to frame; gaps are hidden, not drawn at the origin.
TEST(View, MarkersOfACaptureAreDrawnAndMove) {
  REQUIRE_CHROMIUM();
  const fs::path dir = test::temp_dir();
  const fs::path c3d = fs::path(MTK_SOURCE_DIR) / "tests" / "data" / "c3d" / "dec_integer.c3d";
  const fs::path page = write_view({c3d.string()}, dir / "markers.html");
  const auto dom = browse(page, "?frame=100", "--dump-dom");
  EXPECT_NE(dom.out.find("data-ready=\"true\""), std::string::npos) << dom.out.substr(0, 600) << dom.err;
  EXPECT_EQ(dom.out.find("data-error"), std::string::npos) << dom.out.substr(0, 600);
  EXPECT_NE(dom.out.find("frame 100 / 669"), std::string::npos);
  const Picture first = screenshot(page, 0, "m0.png");
  const Picture later = screenshot(page, 300, "m300.png");
  ASSERT_FALSE(first.pixels.empty());
  // 23 markers of radius 14 mm, about a third of them on each side: a few hundred pixels.
  const int all = figure_pixels(first, 0, 960, 0, 550);
  EXPECT_GT(all, 150);
  EXPECT_GT(figure_pixels(first, 200, 760, 60, 520), 0.95 * all) << "the markers are framed in the middle of the stage";
  int changed = 0;
  for (std::size_t i = 0; i < first.pixels.size(); ++i) changed += first.pixels[i] != later.pixels[i];
  EXPECT_GT(changed, 200) << "frames 0 and 300 look the same";
}

// The detector of page requests can fail: a page that does fetch is caught.
TEST(View, ANetworkRequestOfAPageIsSeenInTheLog) {
  REQUIRE_CHROMIUM();
  const fs::path dir = test::temp_dir();
  test::write_file(
      dir / "probe.html",
      "<!doctype html><img src=\"http://127.0.0.1:9/probe.png\"><script>fetch('https://example.invalid/x').catch(() => {})</script>");
  browse(dir / "probe.html", "", "--dump-dom", dir / "net.json");
  EXPECT_GE(page_requests(dir / "net.json"), 1);
}

TEST(View, AMalformedClipFailsBeforeAnyPageIsWritten) {
  const fs::path dir = test::temp_dir();
  test::write_file(dir / "bad.bvh", "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n");
  for (const auto& inputs : {std::vector<std::string>{(dir / "bad.bvh").string()},
                             std::vector<std::string>{test::sample("09_06.bvh").string(), (dir / "bad.bvh").string()}}) {
    std::vector<std::string> args{"view"};
    args.insert(args.end(), inputs.begin(), inputs.end());
    args.insert(args.end(), {"-o", (dir / "out.html").string()});
    const auto r = test::run_mtk(args);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("bad.bvh:"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "out.html"));
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1) << "no temporary file left";
  }
  const auto wrong = test::run_mtk({"view", test::sample("09_06.bvh").string(), "-o", (dir / "out.png").string()});
  EXPECT_EQ(wrong.status, 1);
  EXPECT_NE(wrong.err.find("name it OUT.html"), std::string::npos) << wrong.err;
  const auto nowhere = test::run_mtk({"view", test::sample("09_06.bvh").string()});
  EXPECT_EQ(nowhere.status, 1);
  EXPECT_NE(nowhere.err.find("-o OUT.html, --serve"), std::string::npos) << nowhere.err;
}

// The clips' share of the page (their base64 text) is within 1.2x the glb of each clip.
TEST(View, ThePageIsNoBiggerThanTheGlbItHoldsPlusTheViewer) {
  const fs::path dir = test::temp_dir();
  for (const char* sample : {"01_01.amc", "09_06.bvh"}) {
    const fs::path page = write_view({test::sample(sample).string()}, dir / (std::string(sample) + ".html"));
    const Clip clip = test::import_path(test::sample(sample));
    const std::string glb = test::export_text(clip, "glb");
    const std::string html = test::read_file(page);
    const std::size_t open = html.find("class=\"mtk-clip\">");
    ASSERT_NE(open, std::string::npos);
    const std::size_t close = html.find("</script>", open);
    const std::size_t payload = close - open;
    EXPECT_LT(payload, 1.2 * glb.size()) << sample;
    std::printf("%s: glb %zu bytes, page %zu bytes (clip %zu, viewer %zu)\n", sample, glb.size(), html.size(), payload,
                html.size() - payload);
  }
}

// The clips' descriptions in a page, in order.
std::vector<nlohmann::json> page_clips(const fs::path& page) {
  const std::string html = test::read_file(page);
  std::vector<nlohmann::json> out;
  const std::string open = "<script type=\"application/json\" class=\"mtk-meta\">";
  for (std::size_t at = html.find(open); at != std::string::npos; at = html.find(open, at + 1)) {
    const std::size_t begin = at + open.size();
    out.push_back(nlohmann::json::parse(html.substr(begin, html.find("</script>", begin) - begin)));
  }
  return out;
}

TEST(View, FramesAndEveryPickWhatThePageHolds) {
  const fs::path dir = test::temp_dir();
  const fs::path page = write_view({test::sample("01_01.amc").string(), test::sample("09_06.bvh").string()}, dir / "part.html",
                                   {"--frames", "100:400", "--every", "2"});
  const auto clips = page_clips(page);
  ASSERT_EQ(clips.size(), 2u);
  EXPECT_EQ(clips[0]["label"], "01_01.amc");
  EXPECT_EQ(clips[0]["frames"], 150) << "frames 100-399 of a 120 fps clip, every 2nd";
  EXPECT_DOUBLE_EQ(clips[0]["fps"].get<double>(), 60.0);
  const Clip short_clip = test::import_path(test::sample("09_06.bvh"));
  const int kept = std::min(400, short_clip.motion.frame_count()) - 100;
  EXPECT_NEAR(clips[1]["frames"].get<int>(), kept / 2.0, 1.0) << "a range past a clip's end stops at its end";
  const auto past = test::run_mtk({"view", test::sample("09_06.bvh").string(), "--frames", "100000:", "-o", (dir / "none.html").string()});
  EXPECT_EQ(past.status, 1);
  EXPECT_NE(past.err.find("past the"), std::string::npos) << past.err;
  EXPECT_FALSE(fs::exists(dir / "none.html"));
}

// (into a folder that does not exist yet: mtk makes it)
TEST(View, SynthViewWritesOnePageOfTheGeneratedClips) {
  const fs::path dir = test::temp_dir() / "new" / "folder";
  const auto r =
      test::run_mtk({"synth", "vrnn", "--frames", "48", "--count", "4", "--seed", "3", "-o", (dir / "gen.bvh").string(), "--view"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "gen_003.bvh"));
  const auto clips = page_clips(dir / "gen.html");
  ASSERT_EQ(clips.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(clips[static_cast<std::size_t>(i)]["label"], "gen_00" + std::to_string(i) + ".bvh");
    EXPECT_EQ(clips[static_cast<std::size_t>(i)]["frames"], 48);
  }
  const auto same = test::run_mtk({"synth", "vrnn", "--frames", "8", "-o", (dir / "x.html").string(), "--view"});
  EXPECT_EQ(same.status, 1) << same.err;
}

TEST(View, ServeServesThePageOnLocalhostUntilInterrupted) {
  const fs::path dir = test::temp_dir();
  const std::string command = "echo $$; exec " + test::quote(MTK_BINARY) + " view " + test::quote(test::sample("09_06.bvh").string()) +
                              " --serve 2>" + test::quote((dir / "err.txt").string());
  FILE* process = ::popen(command.c_str(), "r");
  ASSERT_NE(process, nullptr);
  char line[256] = {};
  ASSERT_NE(std::fgets(line, sizeof line, process), nullptr);
  const int pid = std::stoi(line);
  ASSERT_NE(std::fgets(line, sizeof line, process), nullptr) << test::read_file(dir / "err.txt");
  std::smatch match;
  const std::string url(line);
  ASSERT_TRUE(std::regex_search(url, match, std::regex(R"(^http://127\.0\.0\.1:(\d+)/)"))) << url;
  httplib::Client client("127.0.0.1", std::stoi(match[1]));
  const auto response = client.Get("/");
  ASSERT_TRUE(response) << "no answer from " << url;
  EXPECT_EQ(response->status, 200);
  EXPECT_NE(response->get_header_value("Content-Type").find("text/html"), std::string::npos);
  EXPECT_NE(response->body.find("class=\"mtk-clip\""), std::string::npos);
  EXPECT_NE(response->body.find("<title>09_06.bvh - mtk view</title>"), std::string::npos);
  // Another name for this machine (a rebinding site's) is refused; its own names work.
  const int port = std::stoi(match[1]);
  for (const auto& [host, expected] : std::vector<std::pair<std::string, int>>{
           {"evil.example:" + std::to_string(port), 403}, {"127.0.0.1", 403}, {"localhost:" + std::to_string(port), 200}}) {
    httplib::Client other("127.0.0.1", port);
    const auto answer = other.Get("/", httplib::Headers{{"Host", host}});
    ASSERT_TRUE(answer) << host;
    EXPECT_EQ(answer->status, expected) << host;
    if (expected == 403) EXPECT_EQ(answer->body.find("mtk-clip"), std::string::npos);
  }
  // Slow clients, each sending a header line every 3 s, do not keep others waiting.
  std::vector<int> slow;
  for (int k = 0; k < 16; ++k) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<std::uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
    const std::string head = "GET / HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) + "\r\n";
    ASSERT_GT(::send(fd, head.data(), head.size(), MSG_NOSIGNAL), 0);
    slow.push_back(fd);
  }
  std::thread dribble([&] {
    for (int round = 0; round < 3; ++round) {
      std::this_thread::sleep_for(std::chrono::seconds(3));
      for (int fd : slow) ::send(fd, "X-Slow: 1\r\n", 11, MSG_NOSIGNAL);
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  for (int k = 0; k < 3; ++k) {
    httplib::Client quick("127.0.0.1", port);
    quick.set_read_timeout(3, 0);
    const auto start = std::chrono::steady_clock::now();
    const auto answer = quick.Get("/");
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ASSERT_TRUE(answer) << "a request behind 16 slow clients got no answer";
    EXPECT_EQ(answer->status, 200);
    EXPECT_LT(seconds, 1.0);
    std::this_thread::sleep_for(std::chrono::seconds(2));
  }
  dribble.join();
  for (int fd : slow) ::close(fd);
  ::kill(pid, SIGINT);
  const int status = ::pclose(process);
  EXPECT_TRUE(WIFSIGNALED(status) || WIFEXITED(status)) << "the server stops on Ctrl-C";
  EXPECT_NE(test::read_file(dir / "err.txt").find("Ctrl-C stops"), std::string::npos);
}

}  // namespace
}  // namespace mtk
