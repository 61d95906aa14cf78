#include "amass.hpp"

#include <mtk/error.hpp>
#include <mtk/io.hpp>
#include <mtk/ops/smpl_rig.hpp>

#include <cmath>
#include <cstdio>

namespace mtk::positions {

namespace {

Error bad(const std::string& source, const std::string& why) { return Error(ErrorCode::bad_input, why, SourceLocation{source, 0, 0}); }

// The rotation of an axis-angle vector (its direction the axis, its length the angle).
Quat from_axis_angle(const Vec3& v) {
  const double angle = v.norm();
  if (angle < 1e-12) return Quat::Identity();
  return Quat(Eigen::AngleAxisd(angle, v / angle));
}

// The per-frame axis-angles, (frames, 3 x joints): `poses`, or SMPL-X's split keys in its
// joint order (root, 21 body joints, jaw, two eyes, 15 per hand).
npy::Array pose_array(const npy::ArchiveReader& archive, const std::string& source) {
  if (archive.has("poses")) return archive.array("poses");
  const char* parts[] = {"root_orient", "pose_body", "pose_jaw", "pose_eye", "pose_hand"};
  npy::Array out;
  std::vector<npy::Array> found;
  std::size_t frames = 0, width = 0;
  for (const char* part : parts) {
    if (!archive.has(part)) {
      if (std::string(part) == "root_orient" || std::string(part) == "pose_body")
        throw bad(source, std::string("the AMASS file has neither 'poses' nor '") + part + "'");
      continue;
    }
    npy::Array a = archive.array(part);
    if (a.kind == 'U' || a.shape.size() != 2 || a.shape[1] % 3 != 0)
      throw bad(source, std::string("'") + part + "' must be (frames, 3 x joints), not " + a.shape_text());
    if (!found.empty() && a.shape[0] != frames) throw bad(source, std::string("'") + part + "' has another frame count than 'root_orient'");
    frames = a.shape[0];
    width += a.shape[1];
    found.push_back(std::move(a));
  }
  out.shape = {frames, width};
  out.numbers.resize(frames * width);
  std::size_t column = 0;
  for (const npy::Array& a : found) {
    for (std::size_t f = 0; f < frames; ++f)
      for (std::size_t c = 0; c < a.shape[1]; ++c) out.numbers[f * width + column + c] = a.numbers[f * a.shape[1] + c];
    column += a.shape[1];
  }
  return out;
}

std::string text_of(const npy::ArchiveReader& archive, const std::string& key) {
  if (!archive.has(key)) return {};
  const npy::Array a = archive.array(key);
  return a.kind == 'U' && a.size() == 1 ? a.texts[0] : std::string();
}

}  // namespace

bool is_amass(const npy::ArchiveReader& archive) {
  return (archive.has("poses") || archive.has("root_orient")) && archive.has("trans") && !archive.has("positions");
}

Clip read_amass(const npy::ArchiveReader& archive, const std::string& source, const std::string& body_model, Diagnostics& diagnostics) {
  const npy::Array poses = pose_array(archive, source);
  if (poses.kind == 'U' || poses.shape.size() != 2 || poses.shape[1] % 3 != 0 || poses.shape[0] == 0)
    throw bad(source, "'poses' must be (frames, 3 x joints) axis-angles, not " + poses.shape_text());
  const std::size_t frames = poses.shape[0], posed = poses.shape[1] / 3;
  const npy::Array trans = archive.array("trans");
  if (trans.kind == 'U' || trans.shape.size() != 2 || trans.shape[0] != frames || trans.shape[1] != 3)
    throw bad(source, "'trans' must be (frames, 3) = (" + std::to_string(frames) + ", 3), not " + trans.shape_text());
  std::vector<double> betas;
  if (archive.has("betas")) {
    const npy::Array b = archive.array("betas");
    if (b.kind == 'U' || b.shape.size() > 2) throw bad(source, "'betas' must be numbers, (shapes,) or (1, shapes)");
    betas = b.numbers;
  }
  const std::string gender = text_of(archive, "gender");
  const char* family = posed == 24 ? "SMPL" : posed == 52 ? "SMPL-H" : posed == 55 ? "SMPL-X" : "SMPL-family";
  if (body_model.empty())
    throw Error(ErrorCode::usage,
                std::string("this is AMASS motion (") + family + ", " + std::to_string(posed) + " joints" +
                    (gender.empty() ? std::string() : ", gender " + gender) + "): it needs the " + family +
                    " body model of that gender, which mtk may not ship (its licence forbids it); download it from its authors "
                    "(smpl.is.tue.mpg.de, mano.is.tue.mpg.de, smpl-x.is.tue.mpg.de) and name its model.npz with --opt body_model=PATH",
                SourceLocation{source, 0, 0});
  if (body_model.size() > 4 && body_model.compare(body_model.size() - 4, 4, ".pkl") == 0)
    throw Error(ErrorCode::unsupported,
                "the body model " + body_model +
                    " is a Python pickle (chumpy and scipy objects), which mtk does not read; use the model's .npz (the AMASS and "
                    "SMPL-X downloads include one), or convert it once with NumPy",
                SourceLocation{source, 0, 0});

  const InputSource model_file = InputSource::from_file(body_model);
  const double model_budget = 4.0 * static_cast<double>(model_file.bytes().size()) + 64e6;
  const npy::ArchiveReader model(model_file.bytes(), model_file.name(), model_budget);
  for (const char* key : {"v_template", "shapedirs", "J_regressor", "kintree_table"})
    if (!model.has(key))
      throw bad(model_file.name(), std::string("the body model has no '") + key +
                                       "' (an SMPL-family model.npz holds v_template, shapedirs, J_regressor and kintree_table)");
  const npy::Array templ = model.array("v_template"), regressor = model.array("J_regressor"), tree = model.array("kintree_table");
  if (templ.kind == 'U' || templ.shape.size() != 2 || templ.shape[1] != 3 || templ.shape[0] == 0)
    throw bad(model_file.name(), "'v_template' must be (vertices, 3), not " + templ.shape_text());
  const std::size_t vertices = templ.shape[0];
  if (regressor.kind == 'U' || regressor.shape.size() != 2 || regressor.shape[1] != vertices || regressor.shape[0] == 0)
    throw bad(model_file.name(), "'J_regressor' must be (joints, " + std::to_string(vertices) + "), not " + regressor.shape_text());
  const std::size_t joints = regressor.shape[0];
  if (tree.kind == 'U' || tree.shape.size() != 2 || tree.shape[0] != 2 || tree.shape[1] != joints)
    throw bad(model_file.name(), "'kintree_table' must be (2, " + std::to_string(joints) + "), not " + tree.shape_text());
  if (posed < joints)
    throw bad(source, "the poses hold " + std::to_string(posed) + " joints, the body model " + model_file.name() + " " +
                          std::to_string(joints) + ": it is another model than the motion's");
  if (posed > joints)
    diagnostics.note(source + ": the poses hold " + std::to_string(posed) + " joints, the body model " + std::to_string(joints) +
                     "; the first " + std::to_string(joints) + " are used");

  // The rest shape: the template moved along the shape directions by the betas.
  std::vector<double> shaped = templ.numbers;
  if (!betas.empty()) {
    const npy::Array dirs = model.array("shapedirs");
    if (dirs.kind == 'U' || dirs.shape.size() != 3 || dirs.shape[0] != vertices || dirs.shape[1] != 3)
      throw bad(model_file.name(), "'shapedirs' must be (" + std::to_string(vertices) + ", 3, shapes), not " + dirs.shape_text());
    const std::size_t shapes = dirs.shape[2], used = std::min(shapes, betas.size());
    if (betas.size() > shapes)
      diagnostics.note(source + ": " + std::to_string(betas.size()) + " betas, the body model has " + std::to_string(shapes) +
                       " shape directions; the first " + std::to_string(shapes) + " are used");
    for (std::size_t v = 0; v < vertices * 3; ++v)
      for (std::size_t k = 0; k < used; ++k) shaped[v] += dirs.numbers[v * shapes + k] * betas[k];
  }
  std::vector<Vec3> rest(joints, Vec3::Zero());
  for (std::size_t j = 0; j < joints; ++j)
    for (std::size_t v = 0; v < vertices; ++v) {
      const double w = regressor.numbers[j * vertices + v];
      if (w != 0) rest[j] += w * Vec3(shaped[3 * v], shaped[3 * v + 1], shaped[3 * v + 2]);
    }

  const std::vector<std::string> names = smpl::joint_names(joints);
  Clip clip;
  for (std::size_t j = 0; j < joints; ++j) {
    const double p = tree.numbers[j];  // the first row: parents; the root's is -1 or 2^32 - 1
    Joint joint;
    joint.name = names.empty() ? "joint_" + std::to_string(j) : names[j];
    joint.parent = (j == 0 || p < 0 || p >= static_cast<double>(joints)) ? -1 : static_cast<int>(p);
    if ((j == 0) != (joint.parent < 0) || joint.parent >= static_cast<int>(j))
      throw bad(model_file.name(), "'kintree_table' is not a tree with its root first and each parent before its children");
    joint.offset = j == 0 ? rest[0] : Vec3(rest[j] - rest[static_cast<std::size_t>(joint.parent)]);
    if (j == 0) joint.channels = {Channel::tx, Channel::ty, Channel::tz};
    joint.channels.insert(joint.channels.end(), {Channel::rz, Channel::ry, Channel::rx});
    clip.skeleton.joints.push_back(std::move(joint));
  }
  double fps = 0;
  for (const char* key : {"mocap_framerate", "mocap_frame_rate"})
    if (archive.has(key)) {
      const npy::Array r = archive.array(key);
      if (r.kind != 'U' && r.size() == 1) fps = r.numbers[0];
    }
  if (!(fps > 0) || !std::isfinite(fps) || fps > 10000) {
    fps = 30;
    diagnostics.note(source + ": no mocap_framerate; taken as 30 fps (--filter resample or --opt fps= of the exporter to say otherwise)");
  }
  clip.motion = Motion(static_cast<int>(frames), static_cast<int>(joints), fps, {0});
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t j = 0; j < joints; ++j) {
      const double* a = poses.numbers.data() + f * posed * 3 + 3 * j;
      const Vec3 v(a[0], a[1], a[2]);
      if (!v.allFinite())
        throw bad(source,
                  "the pose of joint " + clip.skeleton[static_cast<int>(j)].name + " at frame " + std::to_string(f) + " is not finite");
      clip.motion.rotation(static_cast<int>(f), static_cast<int>(j)) = from_axis_angle(v);
    }
    const Vec3 t(trans.numbers[3 * f], trans.numbers[3 * f + 1], trans.numbers[3 * f + 2]);
    if (!t.allFinite()) throw bad(source, "'trans' at frame " + std::to_string(f) + " is not finite");
    clip.motion.translation(static_cast<int>(f), 0) = t + rest[0];
  }
  clip.metadata.up = UpAxis::z;
  clip.metadata.metres_per_unit = 1;
  clip.metadata.unit_name = "m";
  // What the AMASS exporter writes back: the body's shape and gender.
  if (!gender.empty()) clip.metadata.properties.emplace_back("gender", gender);
  std::string shape;
  for (double b : betas) {
    char number[32];
    std::snprintf(number, sizeof number, "%.17g", b);
    shape += (shape.empty() ? "" : " ") + std::string(number);
  }
  if (!shape.empty()) clip.metadata.properties.emplace_back("betas", shape);
  char text[96];
  std::snprintf(text, sizeof text, ", %zu joints, %zu betas, %zu frames at %g fps", joints, betas.size(), frames, fps);
  diagnostics.note(source + ": AMASS " + family + " motion on the body model " + model_file.name() + text);
  return clip;
}

}  // namespace mtk::positions
