#pragma once
// The one road from what a user names to clips. Every mtk command that reads motion, the
// Python module and the VRNN's data loader take input as an InputSpec and read it through
// these calls, so each accepts the same paths (files, folders, patterns), --from, --skeleton
// and --opt, with the same errors.

#include <mtk/plugin/input_spec.hpp>
#include <mtk/plugin/registry.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace mtk {

// True for characters that make a path a pattern: * ? [
bool is_pattern(const std::string& path);

// True when the spec may name more than one file: several paths, a folder or a pattern.
bool names_many(const InputSpec& spec);

// Every file the spec names, in the order given (each folder's and pattern's files sorted).
// A folder or pattern takes the files a motion importer claims by extension (or
// only those of `from`); a file named itself is taken whatever its extension. Throws
// Error(io) for a path that does not exist or a folder it cannot list, Error(usage) for a
// pattern or folder that holds no motion file.
std::vector<InputFile> expand_inputs(const Registry& registry, const InputSpec& spec);

// True if the plugin (may be null) declares option `key`.
bool declares(const Plugin* plugin, const std::string& key);

// Splits KEY=VALUE assignments between an importer and an exporter (either may be null): a
// bare KEY goes to whichever declares it (both if both do); "in.KEY" and "out.KEY" pick one.
// An unknown key is Error(usage) listing what each side accepts, or, when only a filter of
// `registry` takes it, saying how to give it to the filter.
void route_options(const std::vector<std::string>& assignments, const Plugin* importer, const Plugin* exporter,
                   OptionValues& importer_options, OptionValues& exporter_options, const Registry* registry = nullptr);

// A file made ready to read: its bytes, the importer chosen for it and the options each side
// takes (exporter options only when an exporter was given).
struct OpenedInput {
  InputSource source;
  const Importer* importer = nullptr;
  OptionValues importer_options;
  OptionValues exporter_options;
};

// Opens `file` as `spec` says: the importer by --from, extension or content, the options
// routed, the skeleton given to an importer that takes one (Error(usage) for one that does
// not). `exporter` (may be null) is the other side of the option routing.
OpenedInput open_input(const Registry& registry, const InputSpec& spec, const std::filesystem::path& file,
                       const Exporter* exporter = nullptr);

// open_input, then the validated read.
Clip read_input(const Registry& registry, const InputSpec& spec, const std::filesystem::path& file, Diagnostics& diagnostics);

}  // namespace mtk
