#include "dataset.hpp"

#include "../model/rng.hpp"

#include <mtk/plugin/registry.hpp>

#include <algorithm>
#include <charconv>
#include <numeric>
#include <ostream>

namespace mtk::vrnn {

namespace fs = std::filesystem;

namespace {

bool has_motion_importer(const Registry& registry, const std::string& ext) {
  for (const auto& r : registry.plugins()) {
    if (r.plugin->kind() != PluginKind::importer || !r.plugin->info().has_motion) continue;
    const auto& exts = r.plugin->info().extensions;
    if (std::find(exts.begin(), exts.end(), ext) != exts.end()) return true;
  }
  return false;
}

}  // namespace

std::vector<fs::path> motion_files(const Registry& registry, const std::vector<fs::path>& inputs) {
  std::vector<fs::path> files;
  for (const fs::path& input : inputs) {
    std::error_code ec;
    if (fs::is_regular_file(input, ec)) {
      files.push_back(input);
      continue;
    }
    if (!fs::is_directory(input, ec)) throw Error(ErrorCode::io, "no such file or folder", SourceLocation{input.string(), 0, 0});
    std::vector<fs::path> found;
    for (auto it = fs::recursive_directory_iterator(input, fs::directory_options::skip_permission_denied, ec);
         !ec && it != fs::recursive_directory_iterator(); it.increment(ec))
      if (it->is_regular_file() && has_motion_importer(registry, lower_extension(it->path()))) found.push_back(it->path());
    if (ec) throw Error(ErrorCode::io, "cannot list the folder: " + ec.message(), SourceLocation{input.string(), 0, 0});
    if (found.empty()) throw Error(ErrorCode::bad_input, "no motion files in this folder", SourceLocation{input.string(), 0, 0});
    std::sort(found.begin(), found.end());
    files.insert(files.end(), found.begin(), found.end());
  }
  return files;
}

std::vector<Dataset::Window> clip_windows(int clip, int frames, int window, int hop) {
  std::vector<Dataset::Window> out;
  for (int first = 0; first + window <= frames; first += hop) out.push_back({clip, first});
  return out;
}

std::vector<RateOverride> parse_rate_overrides(const std::string& text) {
  std::vector<RateOverride> out;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find(';', start);
    if (end == std::string::npos) end = text.size();
    const std::string item = text.substr(start, end - start);
    start = end + 1;
    if (item.empty()) continue;
    const std::size_t eq = item.rfind('=');
    RateOverride o;
    o.path = eq == std::string::npos ? std::string() : item.substr(0, eq);
    const std::string number = eq == std::string::npos ? item : item.substr(eq + 1);
    auto [p, ec] = std::from_chars(number.data(), number.data() + number.size(), o.fps);
    if (ec != std::errc() || p != number.data() + number.size() || !(o.fps > 0) || o.fps > 10000)
      throw Error(ErrorCode::usage, "rates: expected FPS or PATH=FPS with FPS in (0, 10000], got '" + item + "'");
    if (!o.path.empty()) o.path = fs::path(o.path).lexically_normal().string();
    out.push_back(std::move(o));
  }
  return out;
}

double rate_override(const std::vector<RateOverride>& overrides, const fs::path& file) {
  const std::string path = file.lexically_normal().string();
  double fps = 0;
  std::size_t best = 0;
  for (const RateOverride& o : overrides) {
    // A whole path component must match: "salsa" is not a prefix of "salsa2/x.bvh".
    std::string prefix = o.path;
    while (prefix.size() > 1 && prefix.back() == '/') prefix.pop_back();
    const bool matches = prefix.empty() || path == prefix || (path.rfind(prefix, 0) == 0 && path.size() > prefix.size() && path[prefix.size()] == '/');
    if (matches && (fps == 0 || prefix.size() >= best)) {
      fps = o.fps;
      best = prefix.size();
    }
  }
  return fps;
}

Dataset load_dataset(const Registry& registry, const std::vector<fs::path>& inputs, const DataOptions& options, Diagnostics& diagnostics,
                     std::ostream* progress) {
  if (inputs.empty()) throw Error(ErrorCode::usage, "no training data: pass --data DIR (repeatable)");
  Dataset data;
  data.window = options.window;
  const std::vector<fs::path> files = motion_files(registry, inputs);
  std::vector<Dataset::Window> all;
  int done = 0;
  for (const fs::path& file : files) {
    ++done;
    if (progress) *progress << "\rloading " << done << "/" << files.size() << std::flush;
    // Errors already name the file.
    auto skip = [&](const std::string& why, bool problem = true) {
      const std::string text = why.rfind(file.string(), 0) == 0 ? why : file.string() + ": " + why;
      data.skipped.push_back(text);
      if (problem) diagnostics.warning("skipped " + text);
      else diagnostics.note("skipped " + text);
    };
    Clip clip;
    try {
      clip = registry.import_file(file, {}, {}, diagnostics);
    } catch (const Error& e) {
      skip(e.what());
      continue;
    }
    if (const double fps = rate_override(options.rates, file); fps > 0) clip.motion.frame_rate = fps;  // the frames stay, their timing changes
    RigMotion rig;
    try {
      rig = to_rig(registry, std::move(clip), options.map, diagnostics);
    } catch (const Error& e) {
      if (options.map != "auto") throw;  // the user's map must fit every file
      skip(e.what());
      continue;
    }
    if (rig.frames() < options.window) {
      skip("shorter than a window (" + std::to_string(rig.frames()) + " frames at 30 fps, a window is " + std::to_string(options.window) + ")", false);
      continue;
    }
    Dataset::ClipFeatures c;
    c.source = file.string();
    c.frames = rig.frames();
    c.features = compute_features(rig);
    for (int j = 1; j < rig_joints; ++j) {
      double sum = 0;
      for (int f = 0; f < c.frames; ++f) sum += (rig.at(f, j) - rig.at(f, rig_parents[static_cast<std::size_t>(j)])).norm();
      c.bone_length[static_cast<std::size_t>(j)] = sum / c.frames;
    }
    for (double v : c.features)
      if (!std::isfinite(v)) throw Error(ErrorCode::bad_input, "non-finite feature value", SourceLocation{file.string(), 0, 0});
    auto windows = clip_windows(static_cast<int>(data.clips.size()), c.frames, options.window, options.hop);
    all.insert(all.end(), windows.begin(), windows.end());
    data.clips.push_back(std::move(c));
  }
  if (progress) *progress << "\r" << std::string(40, ' ') << "\r" << std::flush;
  if (all.size() < 3) {
    std::string where;
    for (const auto& i : inputs) where += (where.empty() ? "" : ", ") + i.string();
    throw Error(ErrorCode::bad_input, "not enough training data in " + where + ": " + std::to_string(all.size()) + " windows of " +
                                          std::to_string(options.window) + " frames from " + std::to_string(data.clips.size()) + " usable of " +
                                          std::to_string(files.size()) + " files (at least 3 needed)");
  }
  // Fisher-Yates with the split seed, then 80/10/10.
  Random rng(options.split_seed, stream_split, 0);
  for (std::size_t i = all.size() - 1; i > 0; --i) std::swap(all[i], all[static_cast<std::size_t>(rng.next() % (i + 1))]);
  const std::size_t n = all.size();
  const std::size_t n_val = std::max<std::size_t>(1, n / 10), n_test = std::max<std::size_t>(1, n / 10);
  const std::size_t n_train = n - n_val - n_test;
  data.train.assign(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(n_train));
  data.validation.assign(all.begin() + static_cast<std::ptrdiff_t>(n_train), all.begin() + static_cast<std::ptrdiff_t>(n_train + n_val));
  data.test.assign(all.begin() + static_cast<std::ptrdiff_t>(n_train + n_val), all.end());
  return data;
}

}  // namespace mtk::vrnn
