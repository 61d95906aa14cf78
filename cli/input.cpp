// The input flags of every command that reads motion; the road itself (expanding paths,
// choosing importers, routing options) is mtk::expand_inputs / open_input in the registry.
#include "cli.hpp"

namespace mtk::cli {

void add_input_options(CLI::App& app, InputSpec& spec, const std::string& opt_help) {
  app.add_option("--from", spec.from, "input format (importer name), instead of the extension")->type_name("FMT");
  app.add_option("--skeleton", spec.skeleton, "ASF skeleton for AMC inputs (default: found beside each)")->type_name("ASF");
  app.add_option("--opt", spec.options, opt_help)->type_name("KEY=VALUE");
}

std::vector<InputFile> input_files(const Context& context, const InputSpec& spec, bool one) {
  std::vector<InputFile> files = expand_inputs(context.registry, spec);
  if (one && files.size() != 1)
    throw Error(ErrorCode::usage, "this command reads one motion file; " + std::to_string(files.size()) + " were named");
  return files;
}

}  // namespace mtk::cli
