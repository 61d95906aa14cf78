// mtk filter IN OUT --filter NAME[:K=V,...]...: clean or transform motion, keeping the format.
#include "conversion.hpp"

namespace mtk::cli {

Command add_filter(CLI::App& parent, Context& context) {
  auto settings = std::make_shared<ConvertSettings>();
  CLI::App* app = parent.add_subcommand("filter", "apply filters (resample, lowpass, mirror, retarget, ...) to a motion file or folder");
  add_conversion_options(*app, *settings);
  return {app, [&context, settings] {
            if (settings->filter_specs.empty()) throw Error(ErrorCode::usage, "mtk filter needs at least one --filter (see mtk plugins)");
            return run_conversion(context, *settings);
          }};
}

}  // namespace mtk::cli
