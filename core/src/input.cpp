#include <mtk/plugin/input.hpp>

#include <fnmatch.h>

#include <algorithm>

namespace mtk {

namespace fs = std::filesystem;

namespace {

// Expands one pattern: `parts` are its components after the fixed base folder.
class PatternWalk {
 public:
  PatternWalk(const Registry& registry, const std::string& from, std::vector<std::string> parts)
      : registry_(registry), from_(from), extensions_(motion_extensions(registry, from)), parts_(std::move(parts)) {}

  std::vector<fs::path> run(const fs::path& base) {
    walk(base, 0);
    std::sort(found_.begin(), found_.end());
    return found_;
  }

 private:
  void walk(const fs::path& dir, std::size_t k) {
    const std::string& part = parts_[k];
    const bool last = k + 1 == parts_.size();
    if (part == "**") {
      if (last) {  // "mocap/**": every motion file below, as a folder input
        const std::vector<fs::path> all = motion_files(registry_, dir.empty() ? fs::path(".") : dir, from_);
        found_.insert(found_.end(), all.begin(), all.end());
        return;
      }
      walk(dir, k + 1);  // '**' may stand for no folder at all
      for (const fs::path& sub : entries(dir, true)) walk(sub, k);
      return;
    }
    for (const fs::path& entry : entries(dir, !last)) {
      if (::fnmatch(part.c_str(), entry.filename().c_str(), FNM_PERIOD) != 0) continue;
      if (!last) {
        walk(entry, k + 1);
        continue;
      }
      std::error_code ec;
      if (fs::is_regular_file(entry, ec) && std::find(extensions_.begin(), extensions_.end(), lower_extension(entry)) != extensions_.end())
        found_.push_back(entry);
    }
  }

  // The entries of `dir` (its folders only, if asked); a folder it may not enter holds nothing.
  static std::vector<fs::path> entries(const fs::path& dir, bool folders_only) {
    std::vector<fs::path> out;
    std::error_code ec;
    const fs::path where = dir.empty() ? fs::path(".") : dir;
    auto it = fs::directory_iterator(where, fs::directory_options::skip_permission_denied, ec);
    for (; !ec && it != fs::directory_iterator(); it.increment(ec)) {
      std::error_code type_ec;
      // A link to a folder is not followed by '**': a link back up would never end.
      if (folders_only && (!it->is_directory(type_ec) || it->is_symlink(type_ec))) continue;
      out.push_back(dir.empty() ? it->path().filename() : it->path());
    }
    if (ec && ec != std::errc::no_such_file_or_directory && ec != std::errc::not_a_directory)
      throw Error(ErrorCode::io, "cannot list the folder: " + ec.message(), SourceLocation{where.string(), 0, 0});
    return out;
  }

  const Registry& registry_;
  const std::string& from_;
  std::vector<std::string> extensions_;
  std::vector<std::string> parts_;
  std::vector<fs::path> found_;
};

std::string option_names(const Plugin* plugin) {
  if (!plugin) return "";
  std::string out;
  for (const auto& o : plugin->info().options) out += (out.empty() ? "" : ", ") + o.name;
  return std::string(to_string(plugin->kind())) + " " + plugin->info().name + ": " + (out.empty() ? "none" : out);
}

}  // namespace

bool is_pattern(const std::string& path) { return path.find_first_of("*?[") != std::string::npos; }

bool names_many(const InputSpec& spec) {
  if (spec.paths.size() != 1) return spec.paths.size() > 1;
  std::error_code ec;
  return is_pattern(spec.paths[0]) || fs::is_directory(spec.paths[0], ec);
}

std::vector<InputFile> expand_inputs(const Registry& registry, const InputSpec& spec) {
  std::vector<InputFile> out;
  // A file named twice is taken twice: a grid may show one clip beside itself.
  auto take = [&](const fs::path& file, fs::path relative) { out.push_back({file, std::move(relative)}); };
  for (const std::string& named : spec.paths) {
    std::error_code ec;
    if (is_pattern(named)) {
      // The fixed folders before the first component with a wildcard, then the rest.
      fs::path base;
      std::vector<std::string> parts;
      for (const fs::path& part : fs::path(named)) {
        if (parts.empty() && !is_pattern(part.string()))
          base /= part;
        else if (!part.empty())
          parts.push_back(part.string());
      }
      const std::vector<fs::path> found = PatternWalk(registry, spec.from, parts).run(base);
      if (found.empty()) throw Error(ErrorCode::usage, "no motion files match '" + named + "'");
      for (const fs::path& f : found) take(f, base.empty() ? f : f.lexically_relative(base));
    } else if (fs::is_directory(named, ec)) {
      const std::vector<fs::path> found = motion_files(registry, named, spec.from);
      if (found.empty()) throw Error(ErrorCode::usage, "no motion files in this folder", SourceLocation{named, 0, 0});
      for (const fs::path& f : found) take(f, f.lexically_relative(named));
    } else {
      // Named itself: read whatever its extension.
      if (!is_standard_stream(named) && (static_cast<void>(fs::status(named, ec)), ec))
        throw Error(ErrorCode::io, "cannot open: " + ec.message(), SourceLocation{named, 0, 0});
      take(named, fs::path(named).filename());
    }
  }
  return out;
}

bool declares(const Plugin* plugin, const std::string& key) {
  if (!plugin) return false;
  for (const auto& o : plugin->info().options)
    if (o.name == key) return true;
  return false;
}

void route_options(const std::vector<std::string>& assignments, const Plugin* importer, const Plugin* exporter,
                   OptionValues& importer_options, OptionValues& exporter_options, const Registry* registry) {
  for (const std::string& text : assignments) {
    OptionValues one;
    parse_option_assignment(text, one);
    auto [key, value] = *one.begin();
    if (key.rfind("in.", 0) == 0) {
      importer_options[key.substr(3)] = value;
      continue;
    }
    if (key.rfind("out.", 0) == 0) {
      exporter_options[key.substr(4)] = value;
      continue;
    }
    const std::string canonical = canonical_option_key(key);
    const bool to_importer = declares(importer, canonical);
    const bool to_exporter = declares(exporter, canonical);
    if (!to_importer && !to_exporter) {
      std::string known = option_names(importer);
      const std::string other = option_names(exporter);
      if (!other.empty()) known += (known.empty() ? "" : "; ") + other;
      std::string filters;
      if (registry)
        for (const auto& r : registry->plugins())
          if (r.plugin->kind() == PluginKind::filter && declares(r.plugin.get(), canonical))
            filters += (filters.empty() ? "" : ", ") + r.plugin->info().name;
      if (!filters.empty())
        throw Error(ErrorCode::usage, "'" + key + "' is an option of the " + filters + " filter, given with the filter: --filter " +
                                          filters.substr(0, filters.find(',')) + ":" + text);
      throw Error(ErrorCode::usage, "no plugin here takes option '" + key + "' (" + known + ")");
    }
    // Both sides taking the key means two things (the bvh importer's unit is the file's,
    // the csv exporter's the one written): sending it to both wrote centimetres labelled
    // metres. The user says which.
    if (to_importer && to_exporter) {
      auto help_of = [&](const Plugin* plugin) {
        for (const auto& o : plugin->info().options)
          if (o.name == canonical) return o.help;
        return std::string();
      };
      throw Error(ErrorCode::usage, "'" + key + "' is an option of both the " + importer->info().name + " importer (" + help_of(importer) +
                                        ") and the " + exporter->info().name + " exporter (" + help_of(exporter) +
                                        "): say which, --opt in." + text + " or --opt out." + text);
    }
    // The key as given: Options::resolve warns about an old spelling.
    if (to_importer) importer_options[key] = value;
    if (to_exporter) exporter_options[key] = value;
  }
}

OpenedInput open_input(const Registry& registry, const InputSpec& spec, const fs::path& file, const Exporter* exporter) {
  OpenedInput opened{InputSource::from_file(file), nullptr, {}, {}};
  opened.importer = &registry.importer_for(opened.source, spec.from);
  route_options(spec.options, opened.importer, exporter, opened.importer_options, opened.exporter_options, &registry);
  if (!spec.skeleton.empty()) {
    if (!declares(opened.importer, "skeleton"))
      throw Error(ErrorCode::usage, "--skeleton applies to formats with a separate skeleton file (ASF/AMC); the " +
                                        opened.importer->info().name + " importer takes none");
    opened.importer_options["skeleton"] = spec.skeleton;
  }
  return opened;
}

Clip read_input(const Registry& registry, const InputSpec& spec, const fs::path& file, Diagnostics& diagnostics) {
  const OpenedInput opened = open_input(registry, spec, file);
  return registry.read(*opened.importer, opened.source, opened.importer_options, diagnostics);
}

}  // namespace mtk
