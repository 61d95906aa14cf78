// contacts - foot contact flags per frame (height and speed thresholds, hysteresis, a
// minimum duration), kept with the clip: the CSV and .npz exporters and Python write them.
#include <mtk/ops/contacts.hpp>
#include <mtk/ops/retarget.hpp>
#include <mtk/plugin/registry.hpp>

#include <limits>

namespace {

using namespace mtk;

OptionSpec number_option(const char* name, const char* value, const char* help, double minimum) {
  return {.name = name, .type = OptionType::number, .default_value = value, .help = help, .minimum = minimum};
}

class ContactsFilter final : public Filter {
 public:
  ContactsFilter()
      : Filter(PluginInfo{
            "contacts",
            "foot contacts: a flag per frame for the ankles and toes (or the joints named), from height and speed",
            {},
            {{"joints", OptionType::string, "",
              "joints to test, ';'-separated (joint@end for an End Site); default: the feet the map finds"},
             {"map", OptionType::string, "auto",
              "where the feet are, without joints: a retarget preset (" + retarget_preset_names() +
                  ") or a map file naming LeftFoot, LeftToeBase, RightFoot, RightToeBase"},
             number_option("height", "0.05",
                           "metres above the joint's own ground level (the lowest it gets within half a second) for a contact", 0),
             number_option("speed", "0.75", "metres per second below which a low joint is in contact", 0),
             number_option("hysteresis", "1.5", "a contact lasts while height and speed stay under their thresholds times this", 1),
             number_option("min_duration", "0.067", "seconds: shorter contacts are dropped and shorter gaps between contacts filled",
                           0)}}) {}

  Clip apply(Clip clip, const FilterContext& context) const override {
    ContactSettings settings;
    const Options& o = context.options;
    if (o.has("joints")) {
      const std::string text = o.get("joints");
      for (std::size_t begin = 0; begin <= text.size();) {
        const std::size_t end = std::min(text.find(';', begin), text.size());
        if (end > begin) settings.joints.push_back(text.substr(begin, end - begin));
        begin = end + 1;
      }
    }
    settings.map = o.get("map");
    settings.height = o.get_number("height");
    settings.speed = o.get_number("speed");
    settings.hysteresis = o.get_number("hysteresis");
    settings.min_duration = o.get_number("min_duration");
    clip.contacts = detect_contacts(clip, settings);
    return clip;
  }
};

}  // namespace

MTK_PLUGIN(contacts, "1.0.0") { registry.add(std::make_shared<ContactsFilter>()); }
