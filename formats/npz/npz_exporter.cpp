// .npz export (numpy.load reads it): one clip as arrays, for Python pipelines.
//   fps ()  metres_per_unit ()  up ()  quaternion_order ()
//   joint_names (J,)  parents (J,) int32  offsets (J, 3)
//   positions (F, J, 3)        world joint positions
//   rotations_local (F, J, 4)  quaternions, scalar last (x, y, z, w)
//   rotations_world (F, J, 4)
//   root_translation (F, 3)    the root's local translation (its track, or its offset)
//   contacts (F, K) uint8, contact_joints (K,)   after the contacts filter: 1 where joint k touches the ground
// Lengths are in the clip's unit unless `unit` says otherwise; metres_per_unit says which.
#include <mtk/npy.hpp>

#include <mtk/fk.hpp>
#include <mtk/plugin/registry.hpp>
#include <mtk/units.hpp>

namespace mtk::npz {
namespace {

// UTF-8 to the UTF-32 code units NumPy's "<U" strings hold; a malformed byte becomes U+FFFD.
std::u32string utf32(const std::string& text) {
  std::u32string out;
  for (std::size_t i = 0; i < text.size();) {
    const auto byte = static_cast<unsigned char>(text[i]);
    const int length = byte < 0x80 ? 1 : (byte >> 5) == 0x6 ? 2 : (byte >> 4) == 0xe ? 3 : (byte >> 3) == 0x1e ? 4 : 0;
    char32_t code = length == 1 ? byte : length == 2 ? byte & 0x1f : length == 3 ? byte & 0x0f : byte & 0x07;
    bool valid = length > 0 && i + static_cast<std::size_t>(length) <= text.size();
    for (int k = 1; valid && k < length; ++k) {
      const auto next = static_cast<unsigned char>(text[i + static_cast<std::size_t>(k)]);
      valid = (next & 0xc0) == 0x80;
      code = (code << 6) | (next & 0x3f);
    }
    out += valid ? code : U'\uFFFD';
    i += valid ? static_cast<std::size_t>(length) : 1;
  }
  return out;
}

// Strings as one "<U{n}" array of fixed-width UTF-32 (little-endian, as x86 stores it).
void add_strings(npy::ArchiveWriter& archive, const std::string& name, const std::vector<std::string>& texts, bool scalar) {
  std::vector<std::u32string> wide;
  std::size_t width = 1;
  for (const auto& t : texts) width = std::max(width, wide.emplace_back(utf32(t)).size());
  std::vector<char32_t> cells(width * wide.size(), U'\0');
  for (std::size_t k = 0; k < wide.size(); ++k)
    std::copy(wide[k].begin(), wide[k].end(), cells.begin() + static_cast<std::ptrdiff_t>(k * width));
  std::vector<std::size_t> shape;
  if (!scalar) shape.push_back(texts.size());
  archive.add(name, "<U" + std::to_string(width), shape, cells.data(), cells.size() * sizeof(char32_t));
}

void add_doubles(npy::ArchiveWriter& archive, const std::string& name, const std::vector<std::size_t>& shape,
                 const std::vector<double>& values) {
  archive.add(name, "<f8", shape, values.data(), values.size() * sizeof(double));
}

class NpzExporter final : public Exporter {
 public:
  NpzExporter()
      : Exporter(PluginInfo{
            "npz",
            "NumPy .npz: world positions, local and world quaternions (x, y, z, w), root translation, skeleton, fps",
            {"npz"},
            {
                {"unit", OptionType::string, "source", "length unit of positions, offsets and root translation: source, m, cm, mm, in"},
                {"compress", OptionType::boolean, "false",
                 "deflate the arrays (numpy.savez_compressed); stored as numpy.savez does otherwise"},
            }}) {}

  void write(const Clip& clip, const ExportContext& context) const override {
    const Skeleton& skeleton = clip.skeleton;
    const Motion& motion = clip.motion;
    const double scale = output_length_scale(clip.metadata.metres_per_unit, context.options.get("unit"));
    const auto frames = static_cast<std::size_t>(motion.frame_count()), joints = static_cast<std::size_t>(skeleton.size());

    npy::ArchiveWriter archive(context.options.get_bool("compress"));
    add_doubles(archive, "fps", {}, {motion.frame_rate});
    add_doubles(archive, "metres_per_unit", {}, {clip.metadata.metres_per_unit / scale});
    add_strings(archive, "up", {to_string(clip.metadata.up)}, true);
    add_strings(archive, "quaternion_order", {"xyzw"}, true);
    std::vector<std::string> names;
    std::vector<std::int32_t> parents;
    std::vector<double> offsets;
    for (const Joint& j : skeleton.joints) {
      names.push_back(j.name);
      parents.push_back(j.parent);
      for (int a = 0; a < 3; ++a) offsets.push_back(j.offset[a] * scale);
    }
    add_strings(archive, "joint_names", names, false);
    archive.add("parents", "<i4", {joints}, parents.data(), parents.size() * sizeof(std::int32_t));
    add_doubles(archive, "offsets", {joints, 3}, offsets);

    std::vector<double> positions, world, local, root;
    positions.reserve(frames * joints * 3);
    world.reserve(frames * joints * 4);
    local.reserve(frames * joints * 4);
    std::vector<Quat> world_rotations(joints);
    std::vector<Vec3> world_positions(joints);
    for (int f = 0; f < motion.frame_count(); ++f) {
      world_pose(skeleton, motion, f, world_rotations, world_positions);
      for (std::size_t j = 0; j < joints; ++j) {
        for (int a = 0; a < 3; ++a) positions.push_back(world_positions[j][a] * scale);
        world.insert(world.end(), world_rotations[j].coeffs().data(), world_rotations[j].coeffs().data() + 4);
        const Quat& q = motion.rotation(f, static_cast<int>(j));
        local.insert(local.end(), q.coeffs().data(), q.coeffs().data() + 4);
      }
      const Vec3 t = joints ? local_translation(skeleton, motion, f, 0) : Vec3::Zero();
      for (int a = 0; a < 3; ++a) root.push_back(t[a] * scale);
    }
    add_doubles(archive, "positions", {frames, joints, 3}, positions);
    add_doubles(archive, "rotations_local", {frames, joints, 4}, local);
    add_doubles(archive, "rotations_world", {frames, joints, 4}, world);
    add_doubles(archive, "root_translation", {frames, 3}, root);
    if (!clip.contacts.empty()) {
      add_strings(archive, "contact_joints", clip.contacts.joints, false);
      archive.add("contacts", "|u1", {frames, clip.contacts.joints.size()}, clip.contacts.flags.data(), clip.contacts.flags.size());
    }
    archive.write(context.sink.stream());
  }
};

}  // namespace
}  // namespace mtk::npz

MTK_PLUGIN(npz, "1.0.0") { registry.add(std::make_shared<mtk::npz::NpzExporter>()); }
