#pragma once
// The one place plugins are registered and looked up. Built-in formats and outside plugin
// libraries go through the same add() calls; nothing in mtk switches on a format name.
// The registry is also the exception boundary: whatever a plugin throws comes out as an
// mtk::Error naming the plugin (and the file).

#include <mtk/plugin/abi.hpp>
#include <mtk/plugin/exporter.hpp>
#include <mtk/plugin/filter.hpp>
#include <mtk/plugin/importer.hpp>
#include <mtk/plugin/synthesizer.hpp>

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace mtk {

struct PluginRecord {
  std::shared_ptr<const Plugin> plugin;
  std::string library;  // entry name (e.g. "bvh")
  std::string version;  // the library's version string
  std::string origin;   // "built-in" or the path of the shared library
};

struct PluginLoadFailure {
  std::string path;
  std::string reason;
  std::string to_string() const { return path + ": " + reason; }
};

class Registry {
 public:
  Registry();
  ~Registry();
  Registry(const Registry&) = delete;
  Registry& operator=(const Registry&) = delete;

  // Called from a plugin's register function.
  void add(std::shared_ptr<const Plugin> plugin);

  // Runs an entry's register function; everything it adds is recorded with `origin`.
  // Throws Error(plugin) if the entry is refused (ABI version, name clash, exception).
  void add_entry(const MtkPluginEntry& entry, const std::string& origin);

  // Loads one shared library, or every *.so in a directory (sorted). Refusals are
  // recorded (see failures()) and returned; they never stop mtk.
  std::vector<PluginLoadFailure> load(const std::filesystem::path& path);
  const std::vector<PluginLoadFailure>& failures() const { return failures_; }

  const std::vector<PluginRecord>& plugins() const { return records_; }
  const PluginRecord* find(PluginKind kind, const std::string& name) const;

  // Lookup: an explicit name wins; else the file extension; else content sniffing
  // (importers). Throw Error(usage) saying what is known when nothing fits.
  const Importer& importer_for(const InputSource& source, const std::string& from = {}) const;
  const Exporter& exporter_for(const std::filesystem::path& path, const std::string& to = {}) const;
  const Filter& filter(const std::string& name) const;
  const Synthesizer& synthesizer(const std::string& name) const;

  // The calls into plugin code, each behind the exception boundary.
  Clip read(const Importer& importer, const InputSource& source, const OptionValues& options, Diagnostics& diagnostics) const;
  void write(const Exporter& exporter, const Clip& clip, OutputSink& sink, const OptionValues& options, Diagnostics& diagnostics) const;
  // Several clips into one file; the exporter must declare writes_many().
  void write_many(const Exporter& exporter, const std::vector<const Clip*>& clips, OutputSink& sink, const OptionValues& options,
                  Diagnostics& diagnostics) const;
  Clip apply(const Filter& filter, Clip clip, const OptionValues& options, Diagnostics& diagnostics) const;
  // `prime`: motion the synthesizer continues, or none; `target`: motion it arrives at after
  // the frames it makes (in-betweening), or none.
  std::vector<Clip> synthesize(const Synthesizer& synthesizer, int frames, int count, std::uint64_t seed, const OptionValues& options,
                               Diagnostics& diagnostics, const Clip* prime = nullptr, const Clip* target = nullptr) const;
  // The same clips, each validated and handed to `each` (with its index) as it is made, so
  // that a long run of them is never held at once.
  void synthesize_each(const Synthesizer& synthesizer, int frames, int count, std::uint64_t seed, const OptionValues& options,
                       Diagnostics& diagnostics, const Clip* prime, const std::function<void(Clip&&, int)>& each,
                       const Clip* target = nullptr) const;
  // A synthesizer's task by name; Error(usage) listing the tasks when it has none so named.
  TaskInfo task(const Synthesizer& synthesizer, const std::string& name) const;
  // Runs a synthesizer's task (train, eval, ...): the task must exist, options are checked.
  void run_task(const Synthesizer& synthesizer, const std::string& task, InputSpec input, std::filesystem::path output,
                const OptionValues& options, Diagnostics& diagnostics, std::ostream& out, std::ostream& progress,
                TaskObserver* observer = nullptr) const;

  // Convenience: select, read (validated) / validate, write atomically to a file.
  Clip import_file(const std::filesystem::path& path, const std::string& from, const OptionValues& options, Diagnostics& diagnostics) const;
  void export_file(const Clip& clip, const std::filesystem::path& path, const std::string& to, const OptionValues& options,
                   Diagnostics& diagnostics) const;

 private:
  struct Library;
  std::vector<PluginRecord> records_;
  std::vector<PluginLoadFailure> failures_;
  std::vector<std::unique_ptr<Library>> libraries_;
  // While an entry registers: where its plugins go before they are accepted.
  std::vector<std::shared_ptr<const Plugin>>* staging_ = nullptr;
};

// A filter as the command line writes it: "lowpass:cutoff=6,order=2" -> ("lowpass",
// {cutoff: 6, order: 2}).
std::pair<std::string, OptionValues> parse_filter_spec(const std::string& spec);
// Every spec parsed and its options checked against its filter: an unknown filter or option
// fails (Error(usage)) before any work.
std::vector<std::pair<std::string, OptionValues>> resolve_filter_specs(const Registry& registry, const std::vector<std::string>& specs);

// The extensions (lower-case, no dot) of the importers that read motion, or only of `from`
// when it names one: what a folder listing or a pattern takes.
std::vector<std::string> motion_extensions(const Registry& registry, const std::string& from = {});

// The files under `root` (recursively, sorted) that a motion importer claims by extension,
// or only those `from` claims when it names one: what a folder conversion converts and the
// VRNN trains on. Subfolders it may not enter are skipped; a listing that fails otherwise
// (or a root that is no folder) throws Error(io) naming the folder.
std::vector<std::filesystem::path> motion_files(const Registry& registry, const std::filesystem::path& root, const std::string& from = {});

// The directories searched for plugin libraries: each --plugin-path given, then every entry
// of MTK_PLUGIN_PATH (colon-separated), then <prefix>/lib/mtk/plugins of this mtk.
std::vector<std::filesystem::path> plugin_search_path(const std::vector<std::filesystem::path>& explicit_paths);

}  // namespace mtk
