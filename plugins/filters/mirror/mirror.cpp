// mirror:axis=x - swap left and right and reflect the motion across a plane.
#include <mtk/clip_ops.hpp>
#include <mtk/plugin/registry.hpp>

#include <algorithm>

namespace {

using namespace mtk;

class Mirror final : public Filter {
 public:
  Mirror()
      : Filter(PluginInfo{"mirror",
                          "mirror left/right: joints swapped by name, motion reflected across the plane normal to axis",
                          {},
                          {{"axis", OptionType::choice, "x", "axis normal to the mirror plane", {"x", "y", "z"}}},
                          true,
                          {"markers"}}) {}

  Clip apply(Clip clip, const FilterContext& context) const override {
    const Skeleton& skeleton = clip.skeleton;
    const std::vector<int> partner = mirror_pairs(skeleton).partner;
    const int n = skeleton.size();
    for (int j = 0; j < n; ++j) {
      const int k = partner[static_cast<std::size_t>(j)];
      const int p = skeleton[j].parent, q = skeleton[k].parent;
      if ((p < 0) != (q < 0) || (p >= 0 && partner[static_cast<std::size_t>(p)] != q))
        throw Error(ErrorCode::unsupported,
                    "cannot mirror: '" + skeleton[j].name + "' and '" + skeleton[k].name + "' pair up by name but their parents do not");
      if ((clip.motion.track_of(j) < 0) != (clip.motion.track_of(k) < 0))
        throw Error(ErrorCode::unsupported,
                    "cannot mirror: '" + skeleton[j].name + "' has animated translation and '" + skeleton[k].name + "' has not");
    }
    // Joint j takes what its counterpart had (everything but its name and place), then the
    // whole clip is reflected.
    Clip out = clip;
    for (int j = 0; j < n; ++j) {
      const int k = partner[static_cast<std::size_t>(j)];
      Joint& target = out.skeleton[j];
      const Joint& source = clip.skeleton[k];
      target.offset = source.offset;
      target.channels = source.channels;
      target.composition = source.composition;
      target.channel_frame = source.channel_frame;
      target.end_site = source.end_site;
    }
    const Motion& in = clip.motion;
    for (int f = 0; f < in.frame_count(); ++f) {
      for (int j = 0; j < n; ++j) out.motion.rotation(f, j) = in.rotation(f, partner[static_cast<std::size_t>(j)]);
      for (int t = 0; t < static_cast<int>(in.translated_joints().size()); ++t) {
        int j = in.translated_joints()[static_cast<std::size_t>(t)];
        out.motion.translation(f, t) = in.translation(f, in.track_of(partner[static_cast<std::size_t>(j)]));
      }
    }
    // A contact column takes its counterpart's flags, as its joint takes its motion.
    const Contacts& contacts = clip.contacts;
    const std::size_t columns = contacts.joints.size();
    for (std::size_t c = 0; c < columns; ++c) {
      std::string name = contacts.joints[c], suffix;
      if (const std::size_t at = name.rfind("@end"); at != std::string::npos && at + 4 == name.size()) {
        suffix = "@end";
        name.resize(at);
      }
      const int j = skeleton.find(name);
      if (j < 0) continue;
      const std::string other = skeleton[partner[static_cast<std::size_t>(j)]].name + suffix;
      const auto found = std::find(contacts.joints.begin(), contacts.joints.end(), other);
      if (found == contacts.joints.end()) continue;
      const auto from = static_cast<std::size_t>(found - contacts.joints.begin());
      for (std::size_t f = 0; f < static_cast<std::size_t>(in.frame_count()); ++f)
        out.contacts.flags[f * columns + c] = contacts.flags[f * columns + from];
    }
    // A marker takes its counterpart's track (LASI takes RASI's), then is reflected.
    const std::vector<int> marker_partner = mirror_pairs(clip.markers.names).partner;
    for (int f = 0; f < in.frame_count(); ++f)
      for (std::size_t k = 0; k < clip.markers.count(); ++k)
        out.markers.at(f, k) = clip.markers.at(f, static_cast<std::size_t>(marker_partner[k]));
    Mat3 reflection = Mat3::Identity();
    const std::string& axis = context.options.get("axis");
    reflection(axis == "x" ? 0 : axis == "y" ? 1 : 2, axis == "x" ? 0 : axis == "y" ? 1 : 2) = -1;
    change_basis(out, reflection);
    return out;
  }
};

}  // namespace

MTK_PLUGIN(mirror, "1.0.0") { registry.add(std::make_shared<Mirror>()); }
