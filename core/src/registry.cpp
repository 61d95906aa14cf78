#include <mtk/detail/suggest.hpp>
#include <mtk/plugin/registry.hpp>

#include <dlfcn.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <new>
#include <system_error>

namespace mtk {

namespace fs = std::filesystem;

const char* to_string(PluginKind kind) {
  switch (kind) {
    case PluginKind::importer:
      return "importer";
    case PluginKind::exporter:
      return "exporter";
    case PluginKind::filter:
      return "filter";
    case PluginKind::synthesizer:
      return "synthesizer";
  }
  return "?";
}

// A loaded shared library. Never unloaded: plugin objects and their vtables live in it
// for as long as the process runs.
struct Registry::Library {
  fs::path path;
  void* handle = nullptr;
};

Registry::Registry() = default;
Registry::~Registry() = default;

void Registry::add(std::shared_ptr<const Plugin> plugin) {
  if (!plugin) throw Error(ErrorCode::plugin, "registered a null plugin");
  if (!staging_) throw Error(ErrorCode::internal, "Registry::add called outside a plugin's register function");
  staging_->push_back(std::move(plugin));
}

void Registry::add_entry(const MtkPluginEntry& entry, const std::string& origin) {
  if (entry.abi_version != MTK_PLUGIN_ABI_VERSION)
    throw Error(ErrorCode::plugin, "plugin ABI version " + std::to_string(entry.abi_version) + ", this mtk needs " +
                                       std::to_string(MTK_PLUGIN_ABI_VERSION) + " (rebuild the plugin against this mtk)");
  if (!entry.name || !entry.register_plugins) throw Error(ErrorCode::plugin, "plugin entry has no name or no register function");
  std::vector<std::shared_ptr<const Plugin>> staged;
  staging_ = &staged;
  try {
    entry.register_plugins(*this);
  } catch (const std::exception& e) {
    staging_ = nullptr;
    throw Error(ErrorCode::plugin, std::string("plugin '") + entry.name + "' failed to register: " + e.what());
  } catch (...) {
    staging_ = nullptr;
    throw Error(ErrorCode::plugin, std::string("plugin '") + entry.name + "' failed to register");
  }
  staging_ = nullptr;
  // Accept all or nothing, so a clash leaves no half-registered library behind.
  for (std::size_t i = 0; i < staged.size(); ++i) {
    const PluginInfo& info = staged[i]->info();
    if (info.name.empty()) throw Error(ErrorCode::plugin, std::string("plugin '") + entry.name + "' registered a plugin without a name");
    const PluginRecord* clash = find(staged[i]->kind(), info.name);
    bool clash_within = std::any_of(staged.begin(), staged.begin() + static_cast<std::ptrdiff_t>(i), [&](const auto& other) {
      return other->kind() == staged[i]->kind() && other->info().name == info.name;
    });
    if (clash || clash_within)
      throw Error(ErrorCode::plugin, std::string("an ") + to_string(staged[i]->kind()) + " named '" + info.name +
                                         "' is already registered" + (clash ? " (from " + clash->origin + ")" : ""));
  }
  for (auto& plugin : staged) records_.push_back(PluginRecord{std::move(plugin), entry.name, entry.version ? entry.version : "", origin});
}

namespace {

// Why a plugin file may not be trusted, or empty: it, or the folder it is in, is writable
// by everyone, or belongs to someone other than this user or root (who could swap it).
std::string untrusted_because(const fs::path& file) {
  const uid_t me = ::geteuid();
  const fs::path places[] = {file, file.parent_path()};
  for (const fs::path& p : places) {
    struct stat st {};
    if (::stat(p.c_str(), &st) != 0) continue;  // dlopen says what is wrong
    const char* what = &p == &places[0] ? "the file" : "its folder";
    if (st.st_mode & S_IWOTH)
      return std::string(what) + " is writable by every user (" + p.string() + "): anyone could have put code there; not loaded";
    if (st.st_uid != me && st.st_uid != 0)
      return std::string(what) + " belongs to another user (uid " + std::to_string(st.st_uid) + ", " + p.string() +
             "), who could swap the code; not loaded";
  }
  return {};
}

}  // namespace

std::vector<PluginLoadFailure> Registry::load(const fs::path& path) {
  std::vector<PluginLoadFailure> found;
  auto refuse = [&](const fs::path& file, std::string reason) { found.push_back(PluginLoadFailure{file.string(), std::move(reason)}); };
  std::error_code ec;
  std::vector<fs::path> files;
  if (fs::is_directory(path, ec)) {
    for (const auto& item : fs::directory_iterator(path, ec))
      if (item.path().extension() == ".so") files.push_back(item.path());
    std::sort(files.begin(), files.end());
  } else if (fs::exists(path, ec)) {
    files.push_back(path);
  } else {
    refuse(path, "no such file or directory");
  }
  for (const fs::path& file : files) {
    fs::path canonical = fs::weakly_canonical(file, ec);
    bool already = std::any_of(libraries_.begin(), libraries_.end(), [&](const auto& lib) { return lib->path == canonical; });
    if (already) continue;
    // Loading runs the library's constructors before any check of its entry: code that
    // someone else could have put there is never loaded.
    if (std::string why = untrusted_because(canonical); !why.empty()) {
      refuse(file, why);
      continue;
    }
    dlerror();
    void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* why = dlerror();
      refuse(file, std::string("cannot load: ") + (why ? why : "unknown error"));
      continue;
    }
    auto library = std::make_unique<Library>();
    library->path = canonical;
    library->handle = handle;
    libraries_.push_back(std::move(library));
    using EntryFunction = const MtkPluginEntry* (*)();
    auto function = reinterpret_cast<EntryFunction>(dlsym(handle, MTK_PLUGIN_ENTRY_SYMBOL));
    if (!function) {
      refuse(file, "no " MTK_PLUGIN_ENTRY_SYMBOL "() symbol: not an mtk plugin (build it with mtk_add_plugin)");
      continue;
    }
    const MtkPluginEntry* entry = nullptr;
    try {
      entry = function();
    } catch (const std::exception& e) {
      refuse(file, std::string(MTK_PLUGIN_ENTRY_SYMBOL "() threw: ") + e.what());
      continue;
    } catch (...) {
      refuse(file, MTK_PLUGIN_ENTRY_SYMBOL "() threw");
      continue;
    }
    if (!entry) {
      refuse(file, MTK_PLUGIN_ENTRY_SYMBOL "() returned null");
      continue;
    }
    try {
      add_entry(*entry, file.string());
    } catch (const Error& e) {
      refuse(file, e.message());
    }
  }
  failures_.insert(failures_.end(), found.begin(), found.end());
  return found;
}

const PluginRecord* Registry::find(PluginKind kind, const std::string& name) const {
  for (const auto& r : records_)
    if (r.plugin->kind() == kind && r.plugin->info().name == name) return &r;
  return nullptr;
}

namespace {

// Options::resolve, warning about keys in their mtk 0.1 spelling.
Options resolve_options(const std::vector<OptionSpec>& specs, const OptionValues& given, const std::string& plugin,
                        Diagnostics& diagnostics) {
  std::vector<std::string> old;
  Options resolved = Options::resolve(specs, given, plugin, &old);
  for (const std::string& key : old)
    diagnostics.warning("option '" + key + "' of " + plugin + " is spelled '" + canonical_option_key(key) +
                        "' now; the old spelling is accepted until mtk 0.2");
  return resolved;
}

std::string names_of(const std::vector<PluginRecord>& records, PluginKind kind) {
  std::string out;
  for (const auto& r : records)
    if (r.plugin->kind() == kind) out += (out.empty() ? "" : ", ") + r.plugin->info().name;
  return out.empty() ? "none" : out;
}

template <class T>
const T& by_name(const Registry& registry, const std::vector<PluginRecord>& records, PluginKind kind, const std::string& name) {
  const PluginRecord* r = registry.find(kind, name);
  if (!r) {
    std::vector<std::string> known;
    for (const auto& record : records)
      if (record.plugin->kind() == kind) known.push_back(record.plugin->info().name);
    const std::string near = closest_name(name, known);
    throw Error(ErrorCode::usage, std::string("no ") + to_string(kind) + " named '" + name + "'" +
                                      (near.empty() ? "" : "; did you mean '" + near + "'?") + " (known: " + names_of(records, kind) + ")");
  }
  return static_cast<const T&>(*r->plugin);
}

template <class T>
const T* by_extension(const std::vector<PluginRecord>& records, PluginKind kind, const std::string& ext) {
  if (ext.empty()) return nullptr;
  for (const auto& r : records) {
    if (r.plugin->kind() != kind) continue;
    const auto& exts = r.plugin->info().extensions;
    if (std::find(exts.begin(), exts.end(), ext) != exts.end()) return static_cast<const T*>(r.plugin.get());
  }
  return nullptr;
}

// Runs plugin code; whatever escapes becomes an Error naming the plugin and the file.
template <class F>
auto guarded(const Plugin& plugin, const std::string& file, F&& body) -> decltype(body()) {
  const std::string& name = plugin.info().name;
  try {
    return body();
  } catch (const Error& e) {
    throw e.with_plugin(name).with_file(file);
  } catch (const std::bad_alloc&) {
    throw Error(ErrorCode::bad_input, "out of memory", SourceLocation{file, 0, 0}, name);
  } catch (const std::exception& e) {
    throw Error(ErrorCode::plugin, std::string("plugin failed: ") + e.what(), SourceLocation{file, 0, 0}, name);
  } catch (...) {
    throw Error(ErrorCode::plugin, "plugin threw an unknown exception", SourceLocation{file, 0, 0}, name);
  }
}

}  // namespace

const Importer& Registry::importer_for(const InputSource& source, const std::string& from) const {
  if (!from.empty()) return by_name<Importer>(*this, records_, PluginKind::importer, from);
  if (const Importer* i = by_extension<Importer>(records_, PluginKind::importer, source.extension())) return *i;
  std::string_view head = source.head();
  for (const auto& r : records_) {
    if (r.plugin->kind() != PluginKind::importer) continue;
    const auto& importer = static_cast<const Importer&>(*r.plugin);
    if (guarded(importer, source.name(), [&] { return importer.can_read(head); })) return importer;
  }
  std::string ext = source.extension();
  throw Error(ErrorCode::bad_input,
              "cannot tell the format of this file (" + (ext.empty() ? std::string("no extension") : "extension ." + ext) +
                  ", content not recognised); name it with --from (importers: " + names_of(records_, PluginKind::importer) + ")",
              SourceLocation{source.name(), 0, 0});
}

const Exporter& Registry::exporter_for(const fs::path& path, const std::string& to) const {
  if (!to.empty()) return by_name<Exporter>(*this, records_, PluginKind::exporter, to);
  std::string ext = lower_extension(path);
  if (const Exporter* e = by_extension<Exporter>(records_, PluginKind::exporter, ext)) return *e;
  throw Error(ErrorCode::usage,
              "no exporter for " + (ext.empty() ? std::string("a file without extension") : "extension ." + ext) +
                  "; name one with --to (exporters: " + names_of(records_, PluginKind::exporter) + ")",
              SourceLocation{path.string(), 0, 0});
}

const Filter& Registry::filter(const std::string& name) const { return by_name<Filter>(*this, records_, PluginKind::filter, name); }

const Synthesizer& Registry::synthesizer(const std::string& name) const {
  return by_name<Synthesizer>(*this, records_, PluginKind::synthesizer, name);
}

Clip Registry::read(const Importer& importer, const InputSource& source, const OptionValues& options, Diagnostics& diagnostics) const {
  Options resolved = resolve_options(importer.info().options, options, "importer " + importer.info().name, diagnostics);
  auto cut_short = [&] {
    return Error(ErrorCode::io, "the file was cut short by another program while mtk read it; nothing was made of it",
                 SourceLocation{source.name(), 0, 0});
  };
  Clip clip;
  try {
    clip = guarded(importer, source.name(), [&] { return importer.read(ImportContext{source, resolved, diagnostics}); });
  } catch (const Error&) {
    if (source.cut_short_while_read()) throw cut_short();
    throw;
  }
  if (source.cut_short_while_read()) throw cut_short();
  if (clip.metadata.source_path.empty()) clip.metadata.source_path = source.name();
  if (clip.metadata.source_format.empty()) clip.metadata.source_format = importer.info().name;
  validate(clip, source.name());
  return clip;
}

namespace {

std::string marker_count_text(const Clip& clip) {
  return std::to_string(clip.markers.count()) + (clip.markers.count() == 1 ? " marker" : " markers");
}

std::string names_supporting(const Registry& registry, PluginKind kind, std::string_view feature) {
  std::string out;
  for (const PluginRecord& record : registry.plugins())
    if (record.plugin->kind() == kind && record.plugin->supports(feature)) out += (out.empty() ? "" : ", ") + record.plugin->info().name;
  return out.empty() ? "none" : out;
}

// A clip of markers alone reaches only plugins that handle markers; markers reaching one
// that does not are left out, and the user is told.
void check_markers_for_export(const Registry& registry, const Exporter& exporter, const Clip& clip, const std::string& what,
                              Diagnostics& diagnostics) {
  if (clip.markers.empty() || exporter.supports("markers")) return;
  if (!clip.has_skeleton())
    throw Error(ErrorCode::usage,
                "the clip holds markers only (" + marker_count_text(clip) + ", no skeleton); the " + exporter.info().name +
                    " exporter writes joints: write " + names_supporting(registry, PluginKind::exporter, "markers") +
                    ", or solve a skeleton from the markers first (docs/formats.md, \"Markers\")",
                SourceLocation{what, 0, 0});
  diagnostics.note("the " + exporter.info().name + " exporter does not write markers: the clip's " + marker_count_text(clip) +
                   " are left out of " + what);
}

}  // namespace

void Registry::write(const Exporter& exporter, const Clip& clip, OutputSink& sink, const OptionValues& options,
                     Diagnostics& diagnostics) const {
  Options resolved = resolve_options(exporter.info().options, options, "exporter " + exporter.info().name, diagnostics);
  validate(clip, clip.metadata.source_path.empty() ? sink.path().string() : clip.metadata.source_path);
  check_markers_for_export(*this, exporter, clip, sink.path().string(), diagnostics);
  guarded(exporter, sink.path().string(), [&] { exporter.write(clip, ExportContext{sink, resolved, diagnostics}); });
}

void Registry::write_many(const Exporter& exporter, const std::vector<const Clip*>& clips, OutputSink& sink, const OptionValues& options,
                          Diagnostics& diagnostics) const {
  if (!exporter.writes_many())
    throw Error(ErrorCode::usage, "the " + exporter.info().name + " exporter writes one clip per file",
                SourceLocation{sink.path().string(), 0, 0});
  if (clips.empty()) throw Error(ErrorCode::usage, "no clips to write", SourceLocation{sink.path().string(), 0, 0});
  Options resolved = resolve_options(exporter.info().options, options, "exporter " + exporter.info().name, diagnostics);
  for (const Clip* c : clips) {
    validate(*c, c->metadata.source_path.empty() ? sink.path().string() : c->metadata.source_path);
    check_markers_for_export(*this, exporter, *c, sink.path().string(), diagnostics);
  }
  guarded(exporter, sink.path().string(), [&] { exporter.write_many(clips, ExportContext{sink, resolved, diagnostics}); });
}

Clip Registry::apply(const Filter& filter, Clip clip, const OptionValues& options, Diagnostics& diagnostics) const {
  Options resolved = resolve_options(filter.info().options, options, "filter " + filter.info().name, diagnostics);
  std::string what = clip.metadata.source_path;
  const bool keeps_markers = filter.supports("markers");
  if (!clip.has_skeleton() && !clip.markers.empty() && !keeps_markers)
    throw Error(ErrorCode::usage,
                "filter " + filter.info().name + " works on joints, and the clip holds markers only (" + marker_count_text(clip) +
                    "); filters for markers: " + names_supporting(*this, PluginKind::filter, "markers"),
                SourceLocation{what, 0, 0});
  const std::size_t markers_in = clip.markers.count();
  Clip out = guarded(filter, what, [&] { return filter.apply(std::move(clip), FilterContext{resolved, diagnostics, this}); });
  // A filter that does not know markers may have moved the frames or the space under them.
  if (markers_in > 0 && !keeps_markers && !out.markers.empty()) {
    diagnostics.note("filter " + filter.info().name + " does not keep markers: the clip's " + marker_count_text(out) + " are dropped");
    out.markers = Markers{};
  }
  validate(out, what.empty() ? "filter " + filter.info().name : what);
  return out;
}

std::vector<Clip> Registry::synthesize(const Synthesizer& synthesizer, int frames, int count, std::uint64_t seed,
                                       const OptionValues& options, Diagnostics& diagnostics, const Clip* prime, const Clip* target) const {
  Options resolved = resolve_options(synthesizer.info().options, options, "synthesizer " + synthesizer.info().name, diagnostics);
  std::vector<Clip> clips = guarded(synthesizer, std::string(), [&] {
    return synthesizer.synthesize(SynthesisRequest{frames, count, seed, resolved, diagnostics, this, prime, target});
  });
  for (const Clip& c : clips) validate(c, "synthesizer " + synthesizer.info().name);
  return clips;
}

void Registry::synthesize_each(const Synthesizer& synthesizer, int frames, int count, std::uint64_t seed, const OptionValues& options,
                               Diagnostics& diagnostics, const Clip* prime, const std::function<void(Clip&&, int)>& each,
                               const Clip* target) const {
  Options resolved = resolve_options(synthesizer.info().options, options, "synthesizer " + synthesizer.info().name, diagnostics);
  const std::string what = "synthesizer " + synthesizer.info().name;
  int handed = 0;
  SynthesisRequest request{frames, count, seed, resolved, diagnostics, this, prime, target};
  // What `each` throws (a full disk) is the caller's, not the plugin's: it passes through.
  std::exception_ptr failure;
  request.emit = [&](Clip&& clip) {
    if (failure) return;
    try {
      validate(clip, what);
      each(std::move(clip), handed++);
    } catch (...) {
      failure = std::current_exception();
      throw;
    }
  };
  std::vector<Clip> rest;
  try {
    rest = guarded(synthesizer, std::string(), [&] { return synthesizer.synthesize(request); });
  } catch (...) {
    if (failure) std::rethrow_exception(failure);
    throw;
  }
  for (Clip& c : rest) {
    validate(c, what);
    each(std::move(c), handed++);
  }
  if (handed != count) throw Error(ErrorCode::plugin, what + " made " + std::to_string(handed) + " clips, not " + std::to_string(count));
}

TaskInfo Registry::task(const Synthesizer& synthesizer, const std::string& name) const {
  std::vector<TaskInfo> tasks = guarded(synthesizer, std::string(), [&] { return synthesizer.tasks(); });
  auto found = std::find_if(tasks.begin(), tasks.end(), [&](const TaskInfo& t) { return t.name == name; });
  if (found == tasks.end() || !found->run) {
    std::string known;
    for (const auto& t : tasks) known += (known.empty() ? "" : ", ") + t.name;
    throw Error(ErrorCode::usage,
                "synthesizer " + synthesizer.info().name + " has no task '" + name + "' (tasks: " + (known.empty() ? "none" : known) + ")");
  }
  return *found;
}

void Registry::run_task(const Synthesizer& synthesizer, const std::string& task_name, InputSpec input, fs::path output,
                        const OptionValues& options, Diagnostics& diagnostics, std::ostream& out, std::ostream& progress,
                        TaskObserver* observer) const {
  const TaskInfo task = this->task(synthesizer, task_name);
  Options resolved = resolve_options(task.options, options, synthesizer.info().name + " " + task_name, diagnostics);
  guarded(synthesizer, std::string(), [&] {
    task.run(TaskRequest{*this, std::move(input), std::move(output), resolved, diagnostics, out, progress, observer});
  });
}

Clip Registry::import_file(const fs::path& path, const std::string& from, const OptionValues& options, Diagnostics& diagnostics) const {
  InputSource source = InputSource::from_file(path);
  return read(importer_for(source, from), source, options, diagnostics);
}

void Registry::export_file(const Clip& clip, const fs::path& path, const std::string& to, const OptionValues& options,
                           Diagnostics& diagnostics) const {
  const Exporter& exporter = exporter_for(path, to);
  FileOutputSink sink(path);
  write(exporter, clip, sink, options, diagnostics);
  sink.commit();
}

std::pair<std::string, OptionValues> parse_filter_spec(const std::string& spec) {
  std::size_t colon = spec.find(':');
  std::string name = spec.substr(0, colon);
  if (name.empty()) throw Error(ErrorCode::usage, "--filter needs a name: NAME[:KEY=VALUE,...], got '" + spec + "'");
  OptionValues options;
  if (colon != std::string::npos) {
    std::string rest = spec.substr(colon + 1);
    std::size_t start = 0;
    while (start <= rest.size()) {
      std::size_t comma = rest.find(',', start);
      if (comma == std::string::npos) comma = rest.size();
      std::string item = rest.substr(start, comma - start);
      if (!item.empty()) parse_option_assignment(item, options);
      start = comma + 1;
    }
  }
  return {name, options};
}

std::vector<std::pair<std::string, OptionValues>> resolve_filter_specs(const Registry& registry, const std::vector<std::string>& specs) {
  std::vector<std::pair<std::string, OptionValues>> filters;
  for (const auto& spec : specs) {
    auto parsed = parse_filter_spec(spec);
    const Filter& filter = registry.filter(parsed.first);
    Options::resolve(filter.info().options, parsed.second, "filter " + filter.info().name);
    filters.push_back(std::move(parsed));
  }
  return filters;
}

std::vector<std::string> motion_extensions(const Registry& registry, const std::string& from) {
  std::vector<std::string> out;
  for (const auto& r : registry.plugins()) {
    if (r.plugin->kind() != PluginKind::importer || !r.plugin->info().has_motion) continue;
    if (!from.empty() && r.plugin->info().name != from) continue;
    for (const auto& e : r.plugin->info().extensions) out.push_back(e);
  }
  return out;
}

std::vector<fs::path> motion_files(const Registry& registry, const fs::path& root, const std::string& from) {
  const std::vector<std::string> extensions = motion_extensions(registry, from);
  std::vector<fs::path> out;
  std::error_code ec;
  auto it = fs::recursive_directory_iterator(root, fs::directory_options::skip_permission_denied, ec);
  for (; !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    std::error_code type_ec;  // a dangling link is no motion file, and no reason to stop
    if (!it->is_regular_file(type_ec)) continue;
    const std::string ext = lower_extension(it->path());
    if (std::find(extensions.begin(), extensions.end(), ext) != extensions.end()) out.push_back(it->path());
  }
  // A listing cut short would convert or train on part of a corpus without saying so.
  if (ec) throw Error(ErrorCode::io, "cannot list the folder: " + ec.message(), SourceLocation{root.string(), 0, 0});
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<fs::path> plugin_search_path(const std::vector<fs::path>& explicit_paths) {
  std::vector<fs::path> out(explicit_paths);
  if (const char* env = std::getenv("MTK_PLUGIN_PATH")) {
    std::string value(env);
    std::size_t start = 0;
    while (start <= value.size()) {
      std::size_t colon = value.find(':', start);
      if (colon == std::string::npos) colon = value.size();
      if (colon > start) out.emplace_back(value.substr(start, colon - start));
      start = colon + 1;
    }
  }
  // <libdir>/mtk/plugins beside the core library, wherever it was installed (or built).
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&plugin_search_path), &info) && info.dli_fname) {
    std::error_code ec;
    fs::path dir = fs::path(info.dli_fname).parent_path() / "mtk" / "plugins";
    if (fs::is_directory(dir, ec)) out.push_back(dir);
  }
  return out;
}

}  // namespace mtk
