#pragma once
// Import -> filters -> export, for one file, or many (folders, patterns, several paths)
// into a folder; shared by convert and filter.
#include "cli.hpp"

#include <utility>

namespace mtk::cli {

struct ConvertSettings {
  InputSpec input;  // --opt goes to the importer or the exporter, whichever declares the key
  std::string output;
  std::string to;
  std::vector<std::string> filter_specs;                      // as given: NAME[:K=V,...]
  std::vector<std::pair<std::string, OptionValues>> filters;  // parsed
  unsigned jobs = 0;
};

void add_conversion_options(CLI::App& app, ConvertSettings& settings);
int run_conversion(Context& context, ConvertSettings& settings);

}  // namespace mtk::cli
