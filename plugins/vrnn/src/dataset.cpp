#include "dataset.hpp"

#include "../model/rng.hpp"

#include <mtk/plugin/input.hpp>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <map>
#include <numeric>
#include <ostream>
#include <set>

namespace mtk::vrnn {

namespace fs = std::filesystem;

std::string source_key(const std::string& path) {
  const fs::path p(path);
  const std::string stem = p.stem().string();
  std::size_t i = 0;
  while (i < stem.size() && std::isdigit(static_cast<unsigned char>(stem[i]))) ++i;
  std::size_t j = i + 1;
  while (i > 0 && j < stem.size() && std::isdigit(static_cast<unsigned char>(stem[j]))) ++j;
  if (i > 0 && i < stem.size() && stem[i] == '_' && j > i + 1) return "cmu trial " + stem.substr(0, j);
  return (p.parent_path().filename() / p.filename()).string();
}

namespace {

// Whole sources to test, validation and training: the stored lists when they name loaded
// sources, else a tenth each drawn by file name and seed (at least one source each).
void split_by_clip(Dataset& data, const DataOptions& options) {
  std::vector<std::string> sources;
  std::map<std::string, std::size_t> frames;
  for (const auto& c : data.clips) {
    if (!frames.count(c.source)) sources.push_back(c.source);
    frames[c.source] += static_cast<std::size_t>(c.frames);
  }
  std::set<std::string> test, validation;
  std::map<std::string, std::vector<std::string>> by_key;  // a trial's conversions share a key
  for (const auto& s : sources) by_key[source_key(s)].push_back(s);
  auto matches = [&](const std::string& s) {
    auto it = by_key.find(source_key(s));
    return it == by_key.end() ? std::vector<std::string>{} : it->second;
  };
  for (const auto& s : options.test_sources)
    for (const auto& match : matches(s)) test.insert(match);
  for (const auto& s : options.validation_sources)
    for (const auto& match : matches(s)) validation.insert(match);
  if (!options.test_sources.empty() && test.empty())
    throw Error(ErrorCode::bad_input, "none of the model's " + std::to_string(options.test_sources.size()) +
                                          " held-out clips is in this data (first: " + options.test_sources.front() +
                                          "): pass the data it was trained on, from the same folder");
  if (test.empty() && by_key.size() < 3) {
    // Too few files to hold whole ones out: split in time instead. The last windows are
    // tested, the ones before them validate, and training keeps the windows that share no
    // frame with those (unless that would leave it nothing).
    for (std::size_t i = 0; i < data.clips.size(); ++i) {
      const auto& c = data.clips[i];
      auto windows = clip_windows(static_cast<int>(i), c.frames, options.window, options.hop);
      const std::size_t n = windows.size();
      if (n == 0) continue;
      const std::size_t n_test = std::max<std::size_t>(1, n / 10), n_val = n > n_test ? std::max<std::size_t>(1, n / 10) : 0;
      const std::size_t n_train = n - n_test - std::min(n_val, n - n_test);
      data.test.insert(data.test.end(), windows.end() - static_cast<std::ptrdiff_t>(n_test), windows.end());
      data.validation.insert(data.validation.end(), windows.begin() + static_cast<std::ptrdiff_t>(n_train),
                             windows.end() - static_cast<std::ptrdiff_t>(n_test));
      const int held_from = windows[n_train < n ? n_train : n - 1].first;
      std::size_t kept = 0;
      for (std::size_t k = 0; k < n_train; ++k)
        if (windows[k].first + options.window <= held_from) data.train.push_back(windows[k]), ++kept;
      if (kept == 0)
        data.train.insert(data.train.end(), windows.begin(),
                          windows.begin() + static_cast<std::ptrdiff_t>(std::max<std::size_t>(1, n_train)));
    }
    if (data.validation.empty()) data.validation = data.test;
    if (data.train.empty() || data.test.empty()) throw Error(ErrorCode::bad_input, "not enough windows to hold any out");
    return;
  }
  if (test.empty()) {
    // Each trial's split follows from its key and the seed alone, not from which other
    // files loaded: models trained with other window lengths, on more or less data, hold
    // out the same trials. A tenth each to test and validation.
    std::vector<std::pair<std::uint64_t, std::string>> ranked;  // (rank, key)
    for (const auto& [key, members] : by_key) {
      std::uint64_t h = 1469598103934665603ull;  // FNV-1a
      for (unsigned char ch : key) h = (h ^ ch) * 1099511628211ull;
      ranked.emplace_back(Random(options.split_seed, stream_split, h).next(), key);
    }
    std::set<std::string> test_keys, validation_keys;
    for (const auto& [r, key] : ranked) {
      if (r % 10 == 0)
        test_keys.insert(key);
      else if (r % 10 == 1)
        validation_keys.insert(key);
    }
    // Few trials: the lowest-ranked ones, so that each split has one.
    std::sort(ranked.begin(), ranked.end());
    for (const auto& [r, key] : ranked) {
      if (test_keys.size() + validation_keys.size() + 1 >= ranked.size()) break;
      if (test_keys.empty() && !validation_keys.count(key))
        test_keys.insert(key);
      else if (validation_keys.empty() && !test_keys.count(key))
        validation_keys.insert(key);
      else if (!test_keys.empty() && !validation_keys.empty())
        break;
    }
    for (const auto& key : test_keys) test.insert(by_key[key].begin(), by_key[key].end());
    for (const auto& key : validation_keys) validation.insert(by_key[key].begin(), by_key[key].end());
  }
  for (std::size_t i = 0; i < data.clips.size(); ++i) {
    const auto& c = data.clips[i];
    auto windows = clip_windows(static_cast<int>(i), c.frames, options.window, options.hop);
    auto& into = test.count(c.source) ? data.test : validation.count(c.source) ? data.validation : data.train;
    into.insert(into.end(), windows.begin(), windows.end());
  }
  if (data.train.empty() || data.test.empty())
    throw Error(ErrorCode::bad_input, "not enough clips to hold whole clips out: " + std::to_string(sources.size()) + " usable sources");
  if (data.validation.empty()) data.validation = data.test;  // two sources only: validate on the test clip
}

}  // namespace

std::vector<std::string> Dataset::sources(const std::vector<Window>& windows) const {
  std::vector<std::string> out;
  std::set<std::string> seen;
  for (const auto& w : windows) {
    const std::string& s = clips[static_cast<std::size_t>(w.clip)].source;
    if (seen.insert(s).second) out.push_back(s);
  }
  std::sort(out.begin(), out.end());
  return out;
}

void use_rotation_features(Dataset& data, const RestOffsets& rest, bool contacts) {
  for (auto& c : data.clips) {
    RigMotion rig;
    rig.source = c.source;
    rig.positions = c.positions;
    c.features = rotation_features(rig, rest);
    c.bodies = body_frames(rig);
    if (contacts) c.features = with_contact_columns(c.features, rotation_dims, c.positions);
  }
  data.kind = FeatureKind::rotations;
  data.contacts = contacts;
  data.dims = feature_count(FeatureKind::rotations, contacts);
}

std::vector<Vec3> mirrored_positions(const std::vector<Vec3>& positions) {
  std::array<int, rig_joints> other{};
  for (int j = 0; j < rig_joints; ++j) {
    std::string name = rig_names[static_cast<std::size_t>(j)];
    if (name.rfind("Left", 0) == 0)
      name = "Right" + name.substr(4);
    else if (name.rfind("Right", 0) == 0)
      name = "Left" + name.substr(5);
    other[static_cast<std::size_t>(j)] = static_cast<int>(std::find(rig_names.begin(), rig_names.end(), name) - rig_names.begin());
  }
  std::vector<Vec3> out(positions.size());
  for (std::size_t f = 0; f < positions.size() / rig_joints; ++f)
    for (int j = 0; j < rig_joints; ++j) {
      const Vec3& p = positions[f * rig_joints + static_cast<std::size_t>(other[static_cast<std::size_t>(j)])];
      out[f * rig_joints + static_cast<std::size_t>(j)] = Vec3(-p.x(), p.y(), p.z());
    }
  return out;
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
    const bool matches =
        prefix.empty() || path == prefix || (path.rfind(prefix, 0) == 0 && path.size() > prefix.size() && path[prefix.size()] == '/');
    if (matches && (fps == 0 || prefix.size() >= best)) {
      fps = o.fps;
      best = prefix.size();
    }
  }
  return fps;
}

Dataset load_dataset(const Registry& registry, const InputSpec& input, const DataOptions& options, Diagnostics& diagnostics,
                     std::ostream* progress) {
  if (input.paths.empty()) throw Error(ErrorCode::usage, "no training data: pass --data DIR (repeatable)");
  Dataset data;
  data.window = options.window;
  std::vector<fs::path> files;
  for (const InputFile& f : expand_inputs(registry, input)) files.push_back(f.path);
  std::size_t total_windows = 0;
  int done = 0;
  for (const fs::path& file : files) {
    ++done;
    if (progress) *progress << "\rloading " << done << "/" << files.size() << std::flush;
    // Errors already name the file.
    auto skip = [&](const std::string& why, bool problem = true) {
      const std::string text = why.rfind(file.string(), 0) == 0 ? why : file.string() + ": " + why;
      data.skipped.push_back(text);
      if (problem)
        diagnostics.warning("skipped " + text);
      else
        diagnostics.note("skipped " + text);
    };
    Clip clip;
    try {
      clip = read_input(registry, input, file, diagnostics);
    } catch (const Error& e) {
      skip(e.what());
      continue;
    }
    if (const double fps = rate_override(options.rates, file); fps > 0)
      clip.motion.frame_rate = fps;  // the frames stay, their timing changes
    RigMotion rig;
    std::shared_ptr<const Clip> kept;
    try {
      const std::string what = clip.metadata.source_path;
      Clip on_rig = rig_clip(std::move(clip), options.map);
      rig = rig_positions(on_rig, what);
      if (options.keep_clips) kept = std::make_shared<const Clip>(std::move(on_rig));
    } catch (const Error& e) {
      if (options.map != "auto") throw;  // the user's map must fit every file
      skip(e.what());
      continue;
    }
    if (rig.frames() < options.window) {
      skip("shorter than a window (" + std::to_string(rig.frames()) + " frames at 30 fps, a window is " + std::to_string(options.window) +
               ")",
           false);
      continue;
    }
    for (bool mirrored : {false, true}) {
      if (mirrored && !options.mirror) break;
      if (mirrored) rig.positions = mirrored_positions(rig.positions);
      Dataset::ClipFeatures c;
      c.source = file.string();
      c.mirrored = mirrored;
      c.frames = rig.frames();
      c.features = compute_features(rig);
      for (int j = 1; j < rig_joints; ++j) {
        double sum = 0;
        for (int f = 0; f < c.frames; ++f) sum += (rig.at(f, j) - rig.at(f, rig_parents[static_cast<std::size_t>(j)])).norm();
        c.bone_length[static_cast<std::size_t>(j)] = sum / c.frames;
      }
      for (double v : c.features)
        if (!std::isfinite(v)) throw Error(ErrorCode::bad_input, "non-finite feature value", SourceLocation{file.string(), 0, 0});
      c.positions = rig.positions;
      if (!mirrored) c.clip = kept;
      total_windows += clip_windows(0, c.frames, options.window, options.hop).size();
      data.clips.push_back(std::move(c));
    }
  }
  if (progress) *progress << "\r" << std::string(40, ' ') << "\r" << std::flush;
  if (total_windows < 3) {
    std::string where;
    for (const auto& i : input.paths) where += (where.empty() ? "" : ", ") + i;
    throw Error(ErrorCode::bad_input, "not enough training data in " + where + ": " + std::to_string(total_windows) + " windows of " +
                                          std::to_string(options.window) + " frames from " + std::to_string(data.clips.size()) +
                                          " usable of " + std::to_string(files.size()) + " files (at least 3 needed)");
  }
  split_by_clip(data, options);
  return data;
}

Dataset load_dataset(const Registry& registry, const std::vector<fs::path>& paths, const DataOptions& options, Diagnostics& diagnostics,
                     std::ostream* progress) {
  InputSpec input;
  for (const fs::path& p : paths) input.paths.push_back(p.string());
  return load_dataset(registry, input, options, diagnostics, progress);
}

}  // namespace mtk::vrnn
