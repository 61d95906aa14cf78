#include <mtk/gltf_writer.hpp>
#include <mtk/render/body_mesh.hpp>

#include <mtk/clip_ops.hpp>
#include <mtk/error.hpp>
#include <mtk/fk.hpp>
#include <mtk/ops/key_reduction.hpp>

#include <tiny_gltf.h>
#include <nlohmann/json.hpp>

#include <cctype>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

namespace mtk::gltf {
namespace {

// Builds the one binary buffer: each block its own 4-byte aligned buffer view, so every
// accessor is tightly packed and no view needs a byteStride.
class BufferBuilder {
 public:
  BufferBuilder(tinygltf::Model& model, std::size_t expected_bytes) : model_(model) { data_.reserve(expected_bytes); }

  template <class T>
  int accessor(const std::vector<T>& values, int component_type, int type, int components, int target, bool with_bounds = false) {
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = data_.size();
    view.byteLength = values.size() * sizeof(T);
    view.target = target;
    const auto* bytes = reinterpret_cast<const unsigned char*>(values.data());
    data_.insert(data_.end(), bytes, bytes + view.byteLength);
    while (data_.size() % 4) data_.push_back(0);
    model_.bufferViews.push_back(view);

    tinygltf::Accessor a;
    a.bufferView = static_cast<int>(model_.bufferViews.size()) - 1;
    a.byteOffset = 0;
    a.componentType = component_type;
    a.type = type;
    a.count = values.size() / static_cast<std::size_t>(components);
    if (with_bounds) {
      a.minValues.assign(static_cast<std::size_t>(components), std::numeric_limits<double>::infinity());
      a.maxValues.assign(static_cast<std::size_t>(components), -std::numeric_limits<double>::infinity());
      for (std::size_t i = 0; i < values.size(); ++i) {
        const std::size_t k = i % static_cast<std::size_t>(components);
        a.minValues[k] = std::min(a.minValues[k], static_cast<double>(values[i]));
        a.maxValues[k] = std::max(a.maxValues[k], static_cast<double>(values[i]));
      }
    }
    model_.accessors.push_back(std::move(a));
    return static_cast<int>(model_.accessors.size()) - 1;
  }

  const std::vector<unsigned char>& data() const { return data_; }

 private:
  tinygltf::Model& model_;
  std::vector<unsigned char> data_;
};

constexpr int array_buffer = TINYGLTF_TARGET_ARRAY_BUFFER;
constexpr int element_array_buffer = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;

// A URI reference for a file name: unreserved characters as they are, the rest escaped.
std::string uri_of(const std::string& file_name) {
  std::string out;
  for (unsigned char c : file_name) {
    if (std::isalnum(c) || c == '-' || c == '.' || c == '_' || c == '~') {
      out += static_cast<char>(c);
    } else {
      char hex[4];
      std::snprintf(hex, sizeof hex, "%%%02X", c);
      out += hex;
    }
  }
  return out;
}

// Skin and body: joints 0..J-1 are nodes 0..J-1; the mesh gets the next free node.
void add_body(tinygltf::Model& model, BufferBuilder& buffer, const Skeleton& skeleton, const std::vector<Vec3>& rest) {
  const int joints = skeleton.size();
  // Box sizes follow the skeleton's height; a skeleton with no extent at rest (all joints
  // on one point, as in glTF's "simple skin") gets boxes sized for a 1 m figure.
  double height = rest_height(skeleton, UpAxis::y);
  if (!(height > 1e-6)) height = 1.0;
  BodyMesh body = body_mesh(skeleton, rest, height);

  tinygltf::Primitive primitive;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  primitive.attributes["POSITION"] =
      buffer.accessor(body.positions, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 3, array_buffer, true);
  primitive.attributes["NORMAL"] = buffer.accessor(body.normals, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 3, array_buffer);
  const std::size_t n = body.joints.size();
  std::vector<float> weights(4 * n, 0.0f);
  for (std::size_t v = 0; v < n; ++v) weights[4 * v] = 1.0f;  // rigid: all weight on one joint
  if (joints <= 256) {
    std::vector<std::uint8_t> ids(4 * n, 0);
    for (std::size_t v = 0; v < n; ++v) ids[4 * v] = static_cast<std::uint8_t>(body.joints[v]);
    primitive.attributes["JOINTS_0"] = buffer.accessor(ids, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_TYPE_VEC4, 4, array_buffer);
  } else {
    std::vector<std::uint16_t> ids(4 * n, 0);
    for (std::size_t v = 0; v < n; ++v) ids[4 * v] = body.joints[v];
    primitive.attributes["JOINTS_0"] = buffer.accessor(ids, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_VEC4, 4, array_buffer);
  }
  primitive.attributes["WEIGHTS_0"] = buffer.accessor(weights, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, 4, array_buffer);
  primitive.indices = buffer.accessor(body.indices, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, 1, element_array_buffer);

  tinygltf::Material material;
  material.name = "mtk body";
  material.pbrMetallicRoughness.baseColorFactor = {0.8, 0.8, 0.78, 1.0};
  material.pbrMetallicRoughness.metallicFactor = 0.0;
  material.pbrMetallicRoughness.roughnessFactor = 0.8;
  model.materials.push_back(material);
  primitive.material = 0;

  tinygltf::Mesh mesh;
  mesh.name = "body";
  mesh.primitives.push_back(std::move(primitive));
  model.meshes.push_back(std::move(mesh));

  // The bind pose is the rest pose: joint j's global bind transform is a translation to
  // its rest position, so its inverse is the opposite translation (column-major).
  std::vector<float> inverse_bind(16 * static_cast<std::size_t>(joints), 0.0f);
  for (int j = 0; j < joints; ++j) {
    float* m = &inverse_bind[16 * static_cast<std::size_t>(j)];
    m[0] = m[5] = m[10] = m[15] = 1.0f;
    for (int k = 0; k < 3; ++k) m[12 + k] = static_cast<float>(-rest[static_cast<std::size_t>(j)][k]);
  }
  tinygltf::Skin skin;
  skin.name = "skeleton";
  for (int j = 0; j < joints; ++j) skin.joints.push_back(j);
  skin.inverseBindMatrices = buffer.accessor(inverse_bind, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_MAT4, 16, 0);
  skin.skeleton = 0;
  model.skins.push_back(std::move(skin));

  tinygltf::Node node;
  node.name = "body";
  node.mesh = 0;
  node.skin = 0;
  model.nodes.push_back(std::move(node));
  model.scenes[0].nodes.push_back(static_cast<int>(model.nodes.size()) - 1);
}

// `keys`: null for a key per frame (one time accessor shared by every channel), else the
// frames each channel keeps (each its own time accessor, times shared between channels
// that keep the same frames).
void add_animation(tinygltf::Model& model, BufferBuilder& buffer, const Clip& clip, const KeyReduction* keys) {
  const Motion& motion = clip.motion;
  const int frames = motion.frame_count();
  std::vector<int> every(static_cast<std::size_t>(frames));
  for (int f = 0; f < frames; ++f) every[static_cast<std::size_t>(f)] = f;
  std::map<std::vector<int>, int> inputs;
  auto input_of = [&](const std::vector<int>& kept) {
    auto [it, added] = inputs.try_emplace(kept, -1);
    if (added) {
      std::vector<float> times(kept.size());
      for (std::size_t i = 0; i < kept.size(); ++i) times[i] = static_cast<float>(kept[i] / motion.frame_rate);
      it->second = buffer.accessor(times, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, 1, 0, true);
    }
    return it->second;
  };

  tinygltf::Animation animation;
  animation.name = clip.metadata.name.empty() ? "motion" : clip.metadata.name;
  auto channel = [&](int node, const char* path, const std::vector<int>& kept, int output) {
    tinygltf::AnimationSampler sampler;
    sampler.input = input_of(kept);
    sampler.output = output;
    sampler.interpolation = "LINEAR";
    animation.samplers.push_back(sampler);
    tinygltf::AnimationChannel c;
    c.sampler = static_cast<int>(animation.samplers.size()) - 1;
    c.target_node = node;
    c.target_path = path;
    animation.channels.push_back(c);
  };
  std::vector<float> values;
  for (int j = 0; j < clip.skeleton.size(); ++j) {
    const std::vector<int>& kept = keys ? keys->rotation_keys[static_cast<std::size_t>(j)] : every;
    values.assign(4 * kept.size(), 0.0f);
    Quat previous = Quat::Identity();
    for (std::size_t i = 0; i < kept.size(); ++i) {
      Quat q = motion.rotation(kept[i], j).normalized();
      // LINEAR rotation is slerp between stored values: keep neighbours in one hemisphere
      // so no viewer takes the long way round.
      if (i > 0 && q.dot(previous) < 0) q.coeffs() = -q.coeffs();
      previous = q;
      float* out = &values[4 * i];
      out[0] = static_cast<float>(q.x());
      out[1] = static_cast<float>(q.y());
      out[2] = static_cast<float>(q.z());
      out[3] = static_cast<float>(q.w());
    }
    channel(j, "rotation", kept, buffer.accessor(values, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, 4, 0));
  }
  const auto& translated = motion.translated_joints();
  for (std::size_t t = 0; t < translated.size(); ++t) {
    const std::vector<int>& kept = keys ? keys->translation_keys[t] : every;
    values.assign(3 * kept.size(), 0.0f);
    for (std::size_t i = 0; i < kept.size(); ++i)
      for (int k = 0; k < 3; ++k)
        values[3 * i + static_cast<std::size_t>(k)] = static_cast<float>(motion.translation(kept[i], static_cast<int>(t))[k]);
    channel(translated[t], "translation", kept, buffer.accessor(values, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 3, 0));
  }
  model.animations.push_back(std::move(animation));
}

}  // namespace

std::string base64(std::string_view text) {
  const auto* bytes = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t size = text.size();
  static constexpr char digits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out((size + 2) / 3 * 4, '=');
  std::size_t o = 0, i = 0;
  for (; i + 2 < size; i += 3) {
    const std::uint32_t v = (bytes[i] << 16) | (bytes[i + 1] << 8) | bytes[i + 2];
    out[o++] = digits[v >> 18];
    out[o++] = digits[(v >> 12) & 63];
    out[o++] = digits[(v >> 6) & 63];
    out[o++] = digits[v & 63];
  }
  if (i < size) {
    const std::uint32_t v = (bytes[i] << 16) | (i + 1 < size ? bytes[i + 1] << 8 : 0);
    out[o++] = digits[v >> 18];
    out[o++] = digits[(v >> 12) & 63];
    if (i + 1 < size) out[o++] = digits[(v >> 6) & 63];
  }
  return out;
}

void write(const Clip& source, OutputSink& sink, const WriteSettings& settings, Diagnostics& diagnostics) {
  if (source.motion.frame_count() == 0) throw Error(ErrorCode::bad_input, "the clip has no frames to animate");
  // glTF is Y-up and in metres; conversions are exact changes of basis and scale.
  Clip clip = source;
  // JSON strings are UTF-8, and a control character in a node name is no name to any tool.
  const auto clean = [](const std::string& name) { return replace_control_characters(valid_utf8(name)); };
  clip.skeleton = with_writable_names(clip.skeleton, clean, "glTF", diagnostics);
  clip.metadata.name = clean(clip.metadata.name);
  change_basis(clip, up_axis_conversion(clip.metadata.up, UpAxis::y));
  scale_lengths(clip, clip.metadata.metres_per_unit);
  const Skeleton& skeleton = clip.skeleton;

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "mtk";
  model.scenes.emplace_back();
  model.scenes[0].name = clip.metadata.name;
  model.defaultScene = 0;
  for (int j = 0; j < skeleton.size(); ++j) {
    tinygltf::Node node;
    node.name = skeleton[j].name;
    const Vec3& o = skeleton[j].offset;
    if (!o.isZero(0)) node.translation = {o.x(), o.y(), o.z()};
    for (int c : skeleton.children(j)) node.children.push_back(c);
    model.nodes.push_back(std::move(node));
    if (skeleton[j].parent < 0) model.scenes[0].nodes.push_back(j);
  }
  // End sites as unanimated tip nodes (as Blender writes bone tails), after all joints so
  // joint j stays node j; importers that read tips (Blender, mtk) get the bone lengths.
  std::vector<std::string> taken;
  for (const Joint& joint : skeleton.joints) taken.push_back(joint.name);
  for (int j = 0; j < skeleton.size(); ++j) {
    if (!skeleton[j].end_site) continue;
    tinygltf::Node tip;
    tip.name = unique_tip_name(skeleton[j].name, taken);
    const Vec3& e = *skeleton[j].end_site;
    tip.translation = {e.x(), e.y(), e.z()};
    model.nodes[static_cast<std::size_t>(j)].children.push_back(static_cast<int>(model.nodes.size()));
    model.nodes.push_back(std::move(tip));
  }

  const std::size_t animated_floats = static_cast<std::size_t>(clip.motion.frame_count()) *
                                      (1 + 4 * static_cast<std::size_t>(skeleton.size()) + 3 * clip.motion.translated_joints().size());
  BufferBuilder buffer(model, 4 * animated_floats + (settings.body ? 2048 * static_cast<std::size_t>(skeleton.size()) : 0) + 4096);
  if (settings.body) {
    add_body(model, buffer, skeleton, rest_positions(skeleton));
  }
  std::optional<KeyReduction> keys;
  if (settings.reduce_tolerance > 0) keys = reduce_keys(clip.skeleton, clip.motion, settings.reduce_tolerance);
  add_animation(model, buffer, clip, keys ? &*keys : nullptr);

  // tinygltf serializes the scene; the buffer and the container are written here, so the
  // binary data is copied once (tinygltf's stream writer copies it and base64-encodes a
  // byte at a time).
  std::ostringstream json_text;
  if (!tinygltf::TinyGLTF().WriteGltfSceneToStream(&model, json_text, false, false))
    throw Error(ErrorCode::io, "tinygltf could not serialize the scene");
  nlohmann::json document = nlohmann::json::parse(json_text.str());
  const std::vector<unsigned char>& bin = buffer.data();
  nlohmann::json description = {{"byteLength", bin.size()}};
  std::ostream& out = sink.stream();
  switch (settings.container) {
    case Container::glb: {
      document["buffers"] = nlohmann::json::array({description});
      std::string json = document.dump();
      while (json.size() % 4) json += ' ';  // chunks are 4-byte aligned; JSON pads with spaces
      const auto u32 = [&](std::uint32_t v) { out.write(reinterpret_cast<const char*>(&v), 4); };  // little-endian hosts
      const std::size_t total = 12 + 8 + json.size() + 8 + bin.size();
      if (total > 0xFFFFFFFFu)
        throw Error(ErrorCode::unsupported, "the animation needs more than 4 GiB, the limit of a .glb; write .gltf with buffer=bin");
      u32(0x46546C67);  // "glTF"
      u32(2);
      u32(static_cast<std::uint32_t>(total));
      u32(static_cast<std::uint32_t>(json.size()));
      u32(0x4E4F534A);  // "JSON"
      out.write(json.data(), static_cast<std::streamsize>(json.size()));
      u32(static_cast<std::uint32_t>(bin.size()));
      u32(0x004E4942);  // "BIN"
      out.write(reinterpret_cast<const char*>(bin.data()), static_cast<std::streamsize>(bin.size()));
      break;
    }
    case Container::gltf_with_bin: {
      const std::filesystem::path bin_path = sink.path().parent_path() / (sink.path().stem().string() + ".bin");
      description["uri"] = uri_of(bin_path.filename().string());
      document["buffers"] = nlohmann::json::array({description});
      out << document.dump(2) << '\n';
      sink.sibling(bin_path).write(reinterpret_cast<const char*>(bin.data()), static_cast<std::streamsize>(bin.size()));
      break;
    }
    case Container::gltf_embedded: {
      // The data URI is spliced into the text: the JSON writer would escape-check its
      // megabytes character by character.
      const std::string placeholder = "mtk-buffer-data-uri";
      description["uri"] = placeholder;
      document["buffers"] = nlohmann::json::array({description});
      const std::string text = document.dump(2);
      const std::size_t at = text.rfind(placeholder);
      out.write(text.data(), static_cast<std::streamsize>(at));
      out << "data:application/octet-stream;base64," << base64(std::string_view(reinterpret_cast<const char*>(bin.data()), bin.size()));
      out.write(text.data() + at + placeholder.size(), static_cast<std::streamsize>(text.size() - at - placeholder.size()));
      out << '\n';
      break;
    }
  }
}

}  // namespace mtk::gltf
