// Registers the "humanml3d" exporter: a clip on the SMPL rig as the HumanML3D
// representation (frames - 1, 263) in a .npy, what text-to-motion models train on and
// their standard evaluators (FID, R-precision, diversity) read. `mtk convert walk.npz
// walk.npy --to humanml3d`; a clip on another rig is retargeted first
// (--filter retarget:to=an SMPL clip).
#include <mtk/fk.hpp>
#include <mtk/npy.hpp>
#include <mtk/ops/humanml3d.hpp>
#include <mtk/ops/resample.hpp>
#include <mtk/ops/smpl_rig.hpp>
#include <mtk/plugin/registry.hpp>

#include <cmath>

namespace mtk::humanml3d {
namespace {

class HumanML3DExporter final : public Exporter {
 public:
  HumanML3DExporter()
      : Exporter(PluginInfo{
            "humanml3d",
            "HumanML3D features (.npy, frames - 1 x 263, float32) of a clip on the SMPL rig, at 20 fps, as the "
            "dataset's own code computes them",
            {},
            {{"fps", OptionType::number, "20", "frame rate the features are taken at (HumanML3D's is 20; 0 keeps the clip's)", {}, 0, 1000},
             {"dtype", OptionType::choice, "float32", "number type of the array (the dataset's is float32)", {"float32", "float64"}}}}) {}

  void write(const Clip& input, const ExportContext& context) const override {
    // The 22 joints, by name.
    const std::vector<std::string> names = smpl::joint_names(joint_count);
    int index[joint_count];
    std::string missing;
    for (int k = 0; k < joint_count; ++k) {
      index[k] = -1;
      for (int j = 0; j < input.skeleton.size(); ++j)
        if (smpl::canonical_name(input.skeleton[j].name) == names[static_cast<std::size_t>(k)]) index[k] = j;
      if (index[k] < 0) missing += (missing.empty() ? "" : ", ") + names[static_cast<std::size_t>(k)];
    }
    if (!missing.empty())
      throw Error(ErrorCode::usage,
                  "HumanML3D features are taken on SMPL's 22 joints; this clip has no " + missing +
                      ": read SMPL positions or AMASS (the positions importer), or retarget onto such a clip first "
                      "(--filter retarget:to=smpl_clip.bvh)",
                  SourceLocation{input.metadata.source_path, 0, 0});
    const double fps = context.options.get_number("fps");
    const Clip clip = fps > 0 && std::abs(fps - input.motion.frame_rate) > 1e-9 ? resample(input, fps) : input;
    const int frames = clip.motion.frame_count();
    if (frames < 2) throw Error(ErrorCode::usage, "HumanML3D features need at least 2 frames (velocities)");
    // Metres, Y up (the dataset turns every clip to face +Z, so which way Z-up data turns
    // about the vertical does not matter).
    const double metres = clip.metadata.metres_per_unit;
    const bool z_up = clip.metadata.up == UpAxis::z;
    std::vector<Vec3> positions(static_cast<std::size_t>(frames) * joint_count);
    const std::vector<Vec3> world = world_positions(clip);
    const auto joints = static_cast<std::size_t>(clip.skeleton.size());
    for (int f = 0; f < frames; ++f) {
      for (int k = 0; k < joint_count; ++k) {
        const Vec3 v = world[static_cast<std::size_t>(f) * joints + static_cast<std::size_t>(index[k])] * metres;
        positions[static_cast<std::size_t>(f) * joint_count + static_cast<std::size_t>(k)] = z_up ? Vec3(v.x(), v.z(), -v.y()) : v;
      }
    }
    const std::vector<double> values = features(positions, frames);
    for (double v : values)
      if (!std::isfinite(v))
        throw Error(ErrorCode::bad_input,
                    "HumanML3D features are not defined for this clip: two of its joints coincide, or its hips and shoulders give "
                    "no facing direction",
                    SourceLocation{input.metadata.source_path, 0, 0});
    const std::vector<std::size_t> shape = {static_cast<std::size_t>(frames - 1), static_cast<std::size_t>(feature_count)};
    std::ostream& out = context.sink.stream();
    if (context.options.get("dtype") == "float64") {
      out << npy::header("<f8", shape);
      out.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(values.size() * sizeof(double)));
    } else {
      std::vector<float> narrow(values.begin(), values.end());
      out << npy::header("<f4", shape);
      out.write(reinterpret_cast<const char*>(narrow.data()), static_cast<std::streamsize>(narrow.size() * sizeof(float)));
    }
  }
};

}  // namespace
}  // namespace mtk::humanml3d

MTK_PLUGIN(humanml3d, "1.0.0") { registry.add(std::make_shared<mtk::humanml3d::HumanML3DExporter>()); }
