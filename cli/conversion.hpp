#pragma once
// Import -> filters -> export, for one file or a folder tree; shared by convert and filter.
#include "cli.hpp"

#include <utility>

namespace mtk::cli {

struct ConvertSettings {
  std::string input;
  std::string output;
  std::string skeleton;
  std::string from;
  std::string to;
  std::vector<std::string> options;
  std::vector<std::string> filter_specs;                      // as given: NAME[:K=V,...]
  std::vector<std::pair<std::string, OptionValues>> filters;  // parsed
  unsigned jobs = 0;
};

void add_conversion_options(CLI::App& app, ConvertSettings& settings);
int run_conversion(Context& context, ConvertSettings& settings);

}  // namespace mtk::cli
