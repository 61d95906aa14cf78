// root-motion - the root's ground path and heading as a new top joint (the "root motion"
// curve engines import), the body moving in place below it; mode=merge undoes it.
#include <mtk/ops/root_motion.hpp>
#include <mtk/plugin/registry.hpp>

namespace {

using namespace mtk;

class RootMotionFilter final : public Filter {
 public:
  RootMotionFilter()
      : Filter(PluginInfo{"root-motion",
                          "split the root into a ground-projected trajectory with heading (a new top joint, the root motion "
                          "engines import) and the in-place motion below it; mode=merge folds it back",
                          {},
                          {{"mode",
                            OptionType::choice,
                            "split",
                            "split: add the trajectory joint; merge: fold the top joint into its child",
                            {"split", "merge"}},
                           {"name", OptionType::string, "", "name of the new top joint (default: root, or root_motion when taken)"},
                           {"heading", OptionType::boolean, "true",
                            "the trajectory turns with the root's heading (its rotation about the up axis); false: it only moves"}}}) {}

  Clip apply(Clip clip, const FilterContext& context) const override {
    if (context.options.get("mode") == "merge") return merge_root_motion(std::move(clip));
    const std::string name = context.options.has("name") ? context.options.get("name") : "";
    return split_root_motion(std::move(clip), RootMotionSettings{name, context.options.get_bool("heading")});
  }
};

}  // namespace

MTK_PLUGIN(root_motion, "1.0.0") { registry.add(std::make_shared<RootMotionFilter>()); }
