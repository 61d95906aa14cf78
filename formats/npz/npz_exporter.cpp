// .npz export (numpy.load reads it): one clip as arrays, for Python pipelines.
//   fps ()  metres_per_unit ()  up ()  quaternion_order ()
//   joint_names (J,)  parents (J,) int32  offsets (J, 3)
//   positions (F, J, 3)        world joint positions
//   rotations_local (F, J, 4)  quaternions, scalar last (x, y, z, w)
//   rotations_world (F, J, 4)
//   root_translation (F, 3)    the root's local translation (its track, or its offset)
//   contacts (F, K) uint8, contact_joints (K,)   after the contacts filter: 1 where joint k touches the ground
//   markers (F, M, 3), marker_names (M,)         when the clip has markers (C3D): NaN where a marker was not seen
// Lengths are in the clip's unit unless `unit` says otherwise; metres_per_unit says which.
#include <mtk/npy.hpp>

#include <mtk/fk.hpp>
#include <mtk/plugin/registry.hpp>
#include <mtk/units.hpp>

namespace mtk::npz {
namespace {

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
            },
            true,
            {"markers"}}) {}

  void write(const Clip& clip, const ExportContext& context) const override {
    const Skeleton& skeleton = clip.skeleton;
    const Motion& motion = clip.motion;
    const double scale = output_length_scale(clip.metadata.metres_per_unit, context.options.get("unit"));
    const auto frames = static_cast<std::size_t>(motion.frame_count()), joints = static_cast<std::size_t>(skeleton.size());

    npy::ArchiveWriter archive(context.options.get_bool("compress"));
    archive.add_doubles("fps", {}, {motion.frame_rate});
    archive.add_doubles("metres_per_unit", {}, {clip.metadata.metres_per_unit / scale});
    archive.add_texts("up", {to_string(clip.metadata.up)}, true);
    archive.add_texts("quaternion_order", {"xyzw"}, true);
    std::vector<std::string> names;
    std::vector<std::int32_t> parents;
    std::vector<double> offsets;
    for (const Joint& j : skeleton.joints) {
      names.push_back(j.name);
      parents.push_back(j.parent);
      for (int a = 0; a < 3; ++a) offsets.push_back(j.offset[a] * scale);
    }
    archive.add_texts("joint_names", names, false);
    archive.add("parents", "<i4", {joints}, parents.data(), parents.size() * sizeof(std::int32_t));
    archive.add_doubles("offsets", {joints, 3}, offsets);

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
    archive.add_doubles("positions", {frames, joints, 3}, positions);
    archive.add_doubles("rotations_local", {frames, joints, 4}, local);
    archive.add_doubles("rotations_world", {frames, joints, 4}, world);
    archive.add_doubles("root_translation", {frames, 3}, root);
    if (!clip.contacts.empty()) {
      archive.add_texts("contact_joints", clip.contacts.joints, false);
      archive.add("contacts", "|u1", {frames, clip.contacts.joints.size()}, clip.contacts.flags.data(), clip.contacts.flags.size());
    }
    if (!clip.markers.empty()) {
      archive.add_texts("marker_names", clip.markers.names, false);
      std::vector<double> markers;
      markers.reserve(clip.markers.positions.size() * 3);
      for (const Vec3& p : clip.markers.positions)
        for (int a = 0; a < 3; ++a) markers.push_back(p[a] * scale);
      archive.add_doubles("markers", {frames, clip.markers.count(), 3}, markers);
    }
    archive.write(context.sink.stream());
  }
};

}  // namespace
}  // namespace mtk::npz

MTK_PLUGIN(npz, "1.0.0") { registry.add(std::make_shared<mtk::npz::NpzExporter>()); }
