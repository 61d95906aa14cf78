// Registers the "amass" exporter: a clip on the SMPL rig (read from AMASS, or retargeted
// onto such a clip) as AMASS-style SMPL-family parameters, .npz: poses (axis-angles of
// every joint's local rotation, the model's joint order), trans, betas, gender and the
// frame rate, Z up, metres. The clip's rest pose is taken as the model's: true of a clip
// read from AMASS, whose shape (betas) and gender come back as they were read.
#include <mtk/fk.hpp>
#include <mtk/npy.hpp>
#include <mtk/ops/frame_of_reference.hpp>
#include <mtk/ops/smpl_rig.hpp>
#include <mtk/plugin/registry.hpp>

#include <cstdio>
#include <sstream>

namespace mtk::amass {
namespace {

std::string property(const Clip& clip, const std::string& key) {
  for (const auto& [k, v] : clip.metadata.properties)
    if (k == key) return v;
  return {};
}

class AmassExporter final : public Exporter {
 public:
  AmassExporter()
      : Exporter(PluginInfo{"amass",
                            "AMASS-style .npz (poses, trans, betas, gender, frame rate) of a clip on the SMPL, SMPL-H or SMPL-X rig",
                            {},
                            {{"model",
                              OptionType::choice,
                              "auto",
                              "body model family: smpl (24 joints), smplh (52), smplx (55), or auto (the largest the clip has; a body "
                              "without hands is written as SMPL-H with the hands at rest)",
                              {"auto", "smpl", "smplh", "smplx"}}}}) {}

  void write(const Clip& input, const ExportContext& context) const override {
    const Clip clip = to_metres(input.metadata.up == UpAxis::z ? input : to_up_axis(input, UpAxis::z));
    auto find = [&](const std::string& name) {
      for (int j = 0; j < clip.skeleton.size(); ++j)
        if (smpl::canonical_name(clip.skeleton[j].name) == name) return j;
      return -1;
    };
    auto has_all = [&](std::size_t count) {
      for (const std::string& n : smpl::joint_names(count))
        if (find(n) < 0) return false;
      return true;
    };
    std::string model = context.options.get("model");
    const std::size_t count = model == "smpl"    ? 24
                              : model == "smplh" ? 52
                              : model == "smplx" ? 55
                              : has_all(55)      ? 55
                              : has_all(52)      ? 52
                              : has_all(24)      ? 24
                                                 : 52;
    if (model == "auto") model = count == 24 ? "smpl" : count == 52 ? "smplh" : "smplx";
    const std::vector<std::string> names = smpl::joint_names(count);
    const std::vector<int> parents = smpl::parents(count);
    // The body's 22 must be there; hands (and SMPL-X's face) missing stay at rest.
    std::vector<int> index(count, -1);
    std::string missing, at_rest;
    for (std::size_t k = 0; k < count; ++k) {
      index[k] = find(names[k]);
      if (index[k] >= 0) continue;
      (k < 22 ? missing : at_rest) += ((k < 22 ? missing : at_rest).empty() ? "" : ", ") + names[k];
    }
    if (!missing.empty())
      throw Error(ErrorCode::usage,
                  "AMASS parameters are SMPL's joint rotations; this clip has no " + missing +
                      ": read AMASS or SMPL positions, or retarget onto a clip read from AMASS first (--filter retarget:to=smpl_clip.npz)",
                  SourceLocation{input.metadata.source_path, 0, 0});
    for (std::size_t k = 0; k < count; ++k) {
      if (index[k] < 0) continue;
      const int parent = clip.skeleton[index[k]].parent;
      if (parent != (k == 0 ? -1 : index[static_cast<std::size_t>(parents[k])]))
        throw Error(ErrorCode::usage,
                    "joint " + clip.skeleton[index[k]].name + " hangs from " +
                        (parent < 0 ? std::string("nothing") : clip.skeleton[parent].name) + ", in SMPL from " +
                        (k == 0 ? std::string("nothing") : names[static_cast<std::size_t>(parents[k])]) +
                        ": retarget onto a clip read from AMASS first",
                    SourceLocation{input.metadata.source_path, 0, 0});
    }
    if (!at_rest.empty()) context.diagnostics.note("amass: the clip has no " + at_rest + "; written at rest (zero poses)");

    const int frames = clip.motion.frame_count();
    const auto F = static_cast<std::size_t>(frames);
    std::vector<double> poses(F * count * 3, 0.0), trans(F * 3);
    const int root = index[0];
    for (int f = 0; f < frames; ++f) {
      for (std::size_t k = 0; k < count; ++k) {
        if (index[k] < 0) continue;
        Quat q = clip.motion.rotation(f, index[k]);
        if (q.w() < 0) q.coeffs() = -q.coeffs();  // the short way round: an angle of at most half a turn
        const Eigen::AngleAxisd aa(q);
        const Vec3 v = aa.axis() * aa.angle();
        for (int a = 0; a < 3; ++a) poses[(static_cast<std::size_t>(f) * count + k) * 3 + static_cast<std::size_t>(a)] = v[a];
      }
      // AMASS puts the pelvis at trans plus its rest position.
      const Vec3 t = local_translation(clip.skeleton, clip.motion, f, root) - clip.skeleton[root].offset;
      for (int a = 0; a < 3; ++a) trans[static_cast<std::size_t>(f) * 3 + static_cast<std::size_t>(a)] = t[a];
    }
    std::vector<double> betas;
    std::istringstream shape(property(input, "betas"));
    for (double b; shape >> b;) betas.push_back(b);
    std::string gender = property(input, "gender");
    if (betas.empty() || gender.empty())
      context.diagnostics.note(
          "amass: the clip was not read from AMASS, so its shape is not known: written with " +
          std::string(betas.empty() ? "betas of zero (the mean shape)" : "its betas") + (gender.empty() ? ", gender neutral" : "") +
          ", and its rest pose taken as the model's (a clip solved from positions rests in its first frame: retarget it onto a clip "
          "read from AMASS first for SMPL's)");
    if (betas.empty()) betas.assign(16, 0.0);
    if (gender.empty()) gender = "neutral";

    npy::ArchiveWriter archive(false);
    archive.add_doubles("poses", {F, count * 3}, poses);
    archive.add_doubles("trans", {F, 3}, trans);
    archive.add_doubles("betas", {betas.size()}, betas);
    archive.add_texts("gender", {gender}, true);
    archive.add_texts("surface_model_type", {model}, true);
    archive.add_doubles(model == "smplx" ? "mocap_frame_rate" : "mocap_framerate", {}, {clip.motion.frame_rate});
    if (model == "smplx") {  // AMASS's SMPL-X files also split the poses by body part
      const std::pair<const char*, std::pair<std::size_t, std::size_t>> parts[] = {
          {"root_orient", {0, 1}}, {"pose_body", {1, 22}}, {"pose_jaw", {22, 23}}, {"pose_eye", {23, 25}}, {"pose_hand", {25, 55}}};
      for (const auto& [name, range] : parts) {
        std::vector<double> part;
        for (std::size_t f = 0; f < F; ++f)
          part.insert(part.end(), poses.begin() + static_cast<std::ptrdiff_t>((f * count + range.first) * 3),
                      poses.begin() + static_cast<std::ptrdiff_t>((f * count + range.second) * 3));
        archive.add_doubles(name, {F, (range.second - range.first) * 3}, part);
      }
    }
    archive.write(context.sink.stream());
  }
};

}  // namespace
}  // namespace mtk::amass

MTK_PLUGIN(amass, "1.0.0") { registry.add(std::make_shared<mtk::amass::AmassExporter>()); }
