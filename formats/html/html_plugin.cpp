// The "html" exporter: one self-contained page that plays its clips in 3D, side by side and
// in step (what `mtk view` writes). Each clip goes in as the glb the glTF exporter makes
// (Y-up metres, any source's units and axes), its bytes shuffled into four planes,
// deflated, then base64 (the glTF writer's): mocap floats compress to well under the glb's
// size, so the page stays smaller than the glb it holds. Markers (C3D) go beside it as
// float32 positions per frame, Y-up metres, NaN where not seen, packed the same way; a clip
// of markers alone has no glb. Opening the page needs a browser only.
#include <mtk/gltf_writer.hpp>
#include "viewer_page.hpp"

#include <mtk/clip_ops.hpp>
#include <mtk/plugin/registry.hpp>

#include <zlib.h>
#include <nlohmann/json.hpp>

#include <cstring>
#include <filesystem>
#include <ostream>

namespace mtk::html {
namespace {

// Byte k of every 4-byte word into plane k: the sign and exponent bytes of neighbouring
// floats are alike, and deflate finds them once they sit together. The page undoes it.
std::string shuffled(const std::string& bytes) {
  const std::size_t words = bytes.size() / 4;
  std::string out(bytes.size(), '\0');
  for (std::size_t k = 0; k < 4; ++k)
    for (std::size_t i = 0; i < words; ++i) out[k * words + i] = bytes[4 * i + k];
  for (std::size_t i = 4 * words; i < bytes.size(); ++i) out[i] = bytes[i];
  return out;
}

std::string deflated(const std::string& bytes) {
  uLongf size = compressBound(static_cast<uLong>(bytes.size()));
  std::string out(size, '\0');
  const int status = compress2(reinterpret_cast<Bytef*>(out.data()), &size, reinterpret_cast<const Bytef*>(bytes.data()),
                               static_cast<uLong>(bytes.size()), 6);
  if (status != Z_OK) throw Error(ErrorCode::io, "cannot compress a clip for the page (zlib error " + std::to_string(status) + ")");
  out.resize(size);
  return out;
}

std::string escaped_html(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '&')
      out += "&amp;";
    else if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else
      out += c;
  }
  return out;
}

// JSON that can sit inside a <script> element: '<' only occurs inside strings, as \u003c.
std::string script_safe(const nlohmann::json& value) {
  std::string text = value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::string out;
  for (char c : text) out += c == '<' ? std::string("\\u003c") : std::string(1, c);
  return out;
}

std::string label_of(const Clip& clip, std::size_t index) {
  if (!clip.metadata.source_path.empty()) return std::filesystem::path(clip.metadata.source_path).filename().string();
  if (!clip.metadata.name.empty()) return clip.metadata.name;
  return "clip " + std::to_string(index + 1);
}

// The clip's markers as the page draws them: float32 x, y, z per marker per frame, in
// Y-up metres as the glb's joints are, NaN where a marker was not seen.
std::string marker_floats(const Clip& clip) {
  Clip points;
  points.motion = Motion(clip.motion.frame_count(), 0, clip.motion.frame_rate, {});
  points.markers = clip.markers;
  change_basis(points, up_axis_conversion(clip.metadata.up, UpAxis::y));
  scale_lengths(points, clip.metadata.metres_per_unit);
  std::string out(points.markers.positions.size() * 12, '\0');
  char* at = out.data();
  for (const Vec3& p : points.markers.positions)
    for (int a = 0; a < 3; ++a, at += 4) {
      const float v = static_cast<float>(p[a]);
      std::memcpy(at, &v, 4);
    }
  return out;
}

class HtmlExporter final : public Exporter {
 public:
  HtmlExporter()
      : Exporter(PluginInfo{
            "html",
            "3D viewer page (.html): plays the clips side by side in any browser, self-contained (three.js inside, no network)",
            {"html", "htm"},
            {{"mesh", OptionType::choice, "box", "body the page can show over the skeleton: a box per bone, or none", {"box", "none"}},
             {"title", OptionType::string, "", "page title (default: the clips' names)"}},
            true,
            {"markers"}}) {}

  bool writes_many() const override { return true; }
  void write(const Clip& clip, const ExportContext& context) const override { write_many({&clip}, context); }

  void write_many(const std::vector<const Clip*>& clips, const ExportContext& context) const override {
    gltf::WriteSettings settings;
    settings.container = gltf::Container::glb;
    settings.body = context.options.get("mesh") == "box";
    std::string title = context.options.has("title") ? context.options.get("title") : "";
    if (title.empty()) {
      for (std::size_t i = 0; i < clips.size(); ++i) title += (i ? ", " : "") + label_of(*clips[i], i);
      title += " - mtk view";
    }
    std::string head = page_head();
    const std::size_t marker = head.find("@MTK_TITLE@");
    if (marker != std::string::npos) head.replace(marker, 11, escaped_html(title));
    std::ostream& out = context.sink.stream();
    out << head;
    for (std::size_t i = 0; i < clips.size(); ++i) {
      const Clip& clip = *clips[i];
      std::string glb;
      if (clip.has_skeleton()) {
        MemoryOutputSink glb_sink("clip.glb");
        gltf::write(clip, glb_sink, settings, context.diagnostics);
        glb = glb_sink.text();
      }
      // Side of every glb node the page draws: joint j is node j, then the end-site tips in
      // joint order (as the glTF writer lays them out), each on its joint's side.
      const MirrorPairs pairs = mirror_pairs(clip.skeleton);
      nlohmann::json sides = nlohmann::json::array();
      for (int j = 0; j < clip.skeleton.size(); ++j) sides.push_back(pairs.side[static_cast<std::size_t>(j)]);
      for (int j = 0; j < clip.skeleton.size(); ++j)
        if (clip.skeleton[j].end_site) sides.push_back(pairs.side[static_cast<std::size_t>(j)]);
      nlohmann::json marker_sides = nlohmann::json::array();
      for (int side : mirror_pairs(clip.markers.names).side) marker_sides.push_back(side);
      const std::string markers = marker_floats(clip);
      const nlohmann::json meta = {{"label", label_of(clip, i)},
                                   {"fps", clip.motion.frame_rate},
                                   {"frames", clip.motion.frame_count()},
                                   {"glbBytes", glb.size()},
                                   {"sides", sides},
                                   {"markerSides", marker_sides},
                                   {"markerBytes", markers.size()}};
      out << "<script type=\"application/json\" class=\"mtk-meta\">" << script_safe(meta) << "</script>\n";
      out << "<script type=\"application/octet-stream\" class=\"mtk-clip\">" << gltf::base64(deflated(shuffled(glb))) << "</script>\n";
      out << "<script type=\"application/octet-stream\" class=\"mtk-markers\">" << gltf::base64(deflated(shuffled(markers)))
          << "</script>\n";
    }
    out << page_tail();
  }
};

}  // namespace
}  // namespace mtk::html

MTK_PLUGIN(html, "1.0.0") { registry.add(std::make_shared<mtk::html::HtmlExporter>()); }
