// FBX in: the skeleton's models, the chosen animation stack evaluated at the clip's frame
// rate with every transform term, brought to Y up (the file's unit kept and stated).
#include "fbx.hpp"
#include "fbx_curve.hpp"
#include "fbx_document.hpp"
#include "fbx_scene.hpp"
#include "fbx_transform.hpp"

#include <mtk/detail/parallel.hpp>
#include <mtk/error.hpp>
#include <mtk/threads.hpp>
#include <mtk/units.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <set>

namespace mtk::fbx {
namespace {

// The properties a model's transform is made of, as curve nodes name them, and the terms
// they set; a property's index is its "slot".
struct TermProperty {
  std::string_view name;
  Vec3 TransformTerms::*term;
};
constexpr std::array<TermProperty, 9> transform_properties = {{{"Lcl Translation", &TransformTerms::translation},
                                                               {"Lcl Rotation", &TransformTerms::rotation},
                                                               {"Lcl Scaling", &TransformTerms::scaling},
                                                               {"PreRotation", &TransformTerms::pre_rotation},
                                                               {"PostRotation", &TransformTerms::post_rotation},
                                                               {"RotationOffset", &TransformTerms::rotation_offset},
                                                               {"RotationPivot", &TransformTerms::rotation_pivot},
                                                               {"ScalingOffset", &TransformTerms::scaling_offset},
                                                               {"ScalingPivot", &TransformTerms::scaling_pivot}}};

int property_slot(std::string_view name) {
  for (std::size_t k = 0; k < transform_properties.size(); ++k)
    if (transform_properties[k].name == name) return static_cast<int>(k);
  return -1;
}

Vec3& term(TransformTerms& t, int slot) { return t.*transform_properties[static_cast<std::size_t>(slot)].term; }

// One animated property of one model in one layer: a curve per component (or none, then the
// One animated property of one model in one layer: a curve per component (or none, then the
// curve node's own value). Curves are read when sampled, one at a time.
struct AnimatedProperty {
  std::array<const Node*, 3> curve{};  // AnimationCurve objects, or 6.x take channels
  bool legacy = false;
  Vec3 node_value = Vec3::Zero();
  bool has_node_value = false;
};

struct Layer {
  double weight = 1;                                                    // 0..1
  int blend = 0;                                                        // 0 additive, 1 override, 2 override passthrough
  std::map<std::pair<std::int64_t, int>, AnimatedProperty> properties;  // (model, slot)
};

std::vector<Layer> read_layers(const Scene& scene, const Object& stack) {
  std::vector<Layer> layers;
  for (const Connection* to_stack : scene.sources(stack.id)) {
    const Object* layer_object = scene.find(to_stack->child);
    if (!layer_object || layer_object->class_name != "AnimationLayer") continue;
    if (layer_object->properties.number("Mute", 0) != 0) continue;
    Layer layer;
    layer.weight = std::clamp(layer_object->properties.number("Weight", 100), 0.0, 100.0) / 100;
    layer.blend = static_cast<int>(layer_object->properties.number("BlendMode", 0));
    for (const Connection* to_layer : scene.sources(layer_object->id)) {
      const Object* curve_node = scene.find(to_layer->child);
      if (!curve_node || curve_node->class_name != "AnimationCurveNode") continue;
      for (const Connection* target : scene.targets(curve_node->id)) {
        const int slot = property_slot(target->property);
        const Object* model = scene.find(target->parent);
        if (slot < 0 || !model || model->class_name != "Model") continue;
        AnimatedProperty animated;
        static constexpr std::array<std::string_view, 3> components = {"d|X", "d|Y", "d|Z"};
        for (int k = 0; k < 3; ++k) {
          const auto v = curve_node->properties.values(components[static_cast<std::size_t>(k)]);
          if (!v.empty() && v[0].is_number()) {
            animated.node_value[k] = v[0].number;
            animated.has_node_value = true;
          }
        }
        for (const Connection* to_node : scene.sources(curve_node->id)) {
          const Object* curve_object = scene.find(to_node->child);
          if (!curve_object || curve_object->class_name != "AnimationCurve") continue;
          for (int k = 0; k < 3; ++k)
            if (to_node->property == components[static_cast<std::size_t>(k)])
              animated.curve[static_cast<std::size_t>(k)] = curve_object->node;
        }
        layer.properties[{model->id, slot}] = animated;
      }
    }
    layers.push_back(std::move(layer));
  }
  return layers;
}

// The first and last key time over every curve of the layers (for stacks that state no span).
std::optional<std::pair<double, double>> key_range(const Document& document, const std::vector<Layer>& layers, std::uint64_t max_keys) {
  std::optional<std::pair<double, double>> range;
  for (const Layer& layer : layers)
    for (const auto& [key, property] : layer.properties)
      for (const Node* node : property.curve) {
        if (!node) continue;
        if (property.legacy) {
          const Curve curve = read_legacy_curve(document, *node, max_keys);
          if (curve.keys.empty()) continue;
          const double a = curve.keys.front().time, b = curve.keys.back().time;
          range = range ? std::pair{std::min(range->first, a), std::max(range->second, b)} : std::pair{a, b};
          continue;
        }
        const Node* times = document.child(node, "KeyTime");
        if (!times || times->property_count == 0) continue;
        const std::vector<std::int64_t> t = document.integers(document.properties(*times)[0], max_keys);
        if (t.empty()) continue;
        const double a = static_cast<double>(t.front()), b = static_cast<double>(t.back());
        range = range ? std::pair{std::min(range->first, a), std::max(range->second, b)} : std::pair{a, b};
      }
  return range;
}

// One component of one transform property of one node that changes over the take, sampled
// at every frame (as floats when the file stored it so).
struct SampledComponent {
  int node = 0, slot = 0, component = 0;
  std::vector<double> values;
  std::vector<float> single_values;
  double at(int f) const {
    return values.empty() ? static_cast<double>(single_values[static_cast<std::size_t>(f)]) : values[static_cast<std::size_t>(f)];
  }
};

bool moves_translation(int slot) { return slot == 0 || slot >= 5; }

// A take: a 7.x AnimationStack, or a 6.x "Take" of the Takes section.
struct Take {
  std::string name;
  std::int64_t start = 0, stop = 0;  // ticks
  bool has_span = false;
  const Object* stack = nullptr;
  const Node* legacy = nullptr;
};

std::vector<Take> list_takes(const Scene& scene) {
  std::vector<Take> takes;
  for (const Object* stack : scene.of_class("AnimationStack")) {
    Take take{stack->name};
    take.stack = stack;
    for (const char* prefix : {"Local", "Reference"}) {
      const std::string a = std::string(prefix) + "Start", b = std::string(prefix) + "Stop";
      const auto start = stack->properties.values(a), stop = stack->properties.values(b);
      if (!start.empty() && !stop.empty() && stop[0].integer > start[0].integer) {
        take.start = start[0].integer;
        take.stop = stop[0].integer;
        take.has_span = true;
        break;
      }
    }
    takes.push_back(take);
  }
  if (!takes.empty()) return takes;
  const Document& document = scene.document();
  const Node* section = document.child(nullptr, "Takes");
  if (!section) return takes;
  for (std::uint32_t i : document.children(*section)) {
    const Node& node = document.node(i);
    if (node.name != "Take" || node.property_count == 0) continue;
    Take take{document.text(document.properties(node)[0])};
    take.legacy = &node;
    for (const char* span : {"LocalTime", "ReferenceTime"})
      if (const Node* t = document.child(&node, span); t && t->property_count >= 2) {
        const auto p = document.properties(*t);
        if (p[1].integer > p[0].integer) {
          take.start = p[0].integer, take.stop = p[1].integer, take.has_span = true;
          break;
        }
      }
    takes.push_back(take);
  }
  return takes;
}

// A 6.x take's curves: "Model: "Model::name" { Channel: "Transform" { Channel: "T" {
// Channel: "X" { Default, Key } } } }", as one layer.
std::vector<Layer> read_legacy_layers(const Scene& scene, const Node& take) {
  const Document& document = scene.document();
  Layer layer;
  for (std::uint32_t i : document.children(take)) {
    const Node& model_node = document.node(i);
    if (model_node.name != "Model" || model_node.property_count == 0) continue;
    const Object* model = scene.find_named(document.text(document.properties(model_node)[0]));
    if (!model || model->class_name != "Model") continue;
    const Node* transform = nullptr;
    for (std::uint32_t c : document.children(model_node)) {
      const Node& channel = document.node(c);
      if (channel.name == "Channel" && channel.property_count > 0 && document.properties(channel)[0].text == "Transform")
        transform = &channel;
    }
    if (!transform) continue;
    for (std::uint32_t c : document.children(*transform)) {
      const Node& channel = document.node(c);
      if (channel.name != "Channel" || channel.property_count == 0) continue;
      const std::string_view which = document.properties(channel)[0].text;
      const int slot = which == "T" ? 0 : which == "R" ? 1 : which == "S" ? 2 : -1;
      if (slot < 0) continue;
      AnimatedProperty animated;
      animated.legacy = true;
      for (std::uint32_t a : document.children(channel)) {
        const Node& axis = document.node(a);
        if (axis.name != "Channel" || axis.property_count == 0) continue;
        const std::string_view name = document.properties(axis)[0].text;
        const int k = name == "X" ? 0 : name == "Y" ? 1 : name == "Z" ? 2 : -1;
        if (k < 0) continue;
        animated.curve[static_cast<std::size_t>(k)] = &axis;
        if (const Node* d = document.child(&axis, "Default"); d && d->property_count > 0) {
          animated.node_value[k] = document.properties(*d)[0].number;
          animated.has_node_value = true;
        }
      }
      layer.properties[{model->id, slot}] = animated;
    }
  }
  return {layer};
}

bool is_skeleton_type(std::string_view subclass) {
  return subclass == "LimbNode" || subclass == "Root" || subclass == "Limb" || subclass == "Skeleton";
}

bool ends_with_tip_name(std::string name) {
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (std::string_view tip : {"_end", "end", "_nub", "nub", "end_site", "endsite"})
    if (name.size() > tip.size() && name.ends_with(tip)) return true;
  return false;
}

// File axes to Y up, right-handed: X' = the coordinate axis, Y' = up, Z' = front.
Mat3 axis_conversion(const GlobalSettings& s) {
  Mat3 m = Mat3::Zero();
  m(0, s.coord_axis) = s.coord_sign;
  m(1, s.up_axis) = s.up_sign;
  m(2, s.front_axis) = s.front_sign;
  if (s.coord_axis == s.up_axis || s.up_axis == s.front_axis || s.coord_axis == s.front_axis) return Mat3::Identity();
  return m;
}

std::string seconds_text(double seconds) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g s", seconds);
  return buffer;
}

}  // namespace

// The pose each model was bound in, as a world matrix in the file's axes and unit (FBX
// stores 4x4 matrices column by column, the translation last): the BindPose's PoseNodes,
// else the skin clusters' TransformLink, which the SDK writes alike.
std::unordered_map<std::int64_t, WorldTransform> bind_transforms(const Scene& scene) {
  const Document& document = scene.document();
  std::unordered_map<std::int64_t, WorldTransform> out;
  const auto matrix_of = [&](const Node* node) -> std::optional<Eigen::Matrix4d> {
    if (!node) return std::nullopt;
    const auto properties = document.properties(*node);
    if (properties.empty() || !properties[0].is_array()) return std::nullopt;
    const std::vector<double> values = document.numbers(properties[0], 16);
    if (values.size() != 16) document.fail(*node, "a bind matrix has " + std::to_string(values.size()) + " numbers, not 16");
    Eigen::Matrix4d m;
    for (int k = 0; k < 16; ++k) m(k % 4, k / 4) = values[static_cast<std::size_t>(k)];
    if (!m.allFinite()) document.fail(*node, "a bind matrix holds a number that is not finite");
    return m;
  };
  const auto transform_of = [&](const Node& at, const Eigen::Matrix4d& m) {
    WorldTransform w;
    w.position = m.block<3, 1>(0, 3);
    w.linear = m.block<3, 3>(0, 0);
    const PolarFactor polar = polar_factor(w.linear);
    const Mat3& rotation = polar.rotation;
    if (!(polar.singular_values.minCoeff() > 0)) document.fail(at, "a bind matrix is singular");
    w.rotation = Quat(rotation).normalized();
    w.scale = (rotation.transpose() * w.linear).diagonal();
    w.uniform = w.scale.mean();
    w.similar = (w.linear - w.uniform * rotation).norm() <= 1e-9 * std::max(1.0, w.linear.norm());
    return w;
  };
  for (const Object* deformer : scene.of_class("Deformer")) {
    if (deformer->subclass != "Cluster") continue;
    const Node* link = document.child(deformer->node, "TransformLink");
    const auto m = matrix_of(link);
    if (!m) continue;
    for (const Connection* c : scene.sources(deformer->id))
      if (const Object* o = scene.find(c->child); o && o->class_name == "Model") out[o->id] = transform_of(*link, *m);
  }
  // The BindPose wins where both speak: it holds every bone, clusters only the deforming ones.
  for (const Object* pose : scene.of_class("Pose")) {
    if (pose->subclass != "BindPose") continue;
    for (std::uint32_t index : document.children(*pose->node)) {
      const Node& pose_node = document.node(index);
      if (pose_node.name != "PoseNode") continue;
      const Node* id_node = document.child(&pose_node, "Node");
      const auto m = matrix_of(document.child(&pose_node, "Matrix"));
      if (!id_node || !m || document.properties(*id_node).empty()) continue;
      const Property& id = document.properties(*id_node)[0];
      const Object* model = id.is_number() ? scene.find(id.integer) : scene.find_named(document.text(id));
      if (model) out[model->id] = transform_of(pose_node, *m);
    }
  }
  return out;
}

Clip read(const InputSource& source, const ReadSettings& settings, Diagnostics& diagnostics) {
  const std::string& file = source.name();
  const std::string_view bytes = source.bytes();
  const double budget = motion_budget_bytes(settings.max_memory_mb, bytes.size());
  const Document document(bytes, file);
  const Scene scene(document);
  const auto fail = [&](const std::string& message) -> void { throw Error(ErrorCode::bad_input, message, SourceLocation{file, 0, 0}); };

  // The models and their hierarchy.
  const std::vector<const Object*> models = scene.of_class("Model");
  std::unordered_map<std::int64_t, int> model_index;
  for (std::size_t i = 0; i < models.size(); ++i) model_index[models[i]->id] = static_cast<int>(i);
  const int model_count = static_cast<int>(models.size());
  std::vector<int> parent(static_cast<std::size_t>(model_count), -1);
  std::vector<char> skeletal(static_cast<std::size_t>(model_count), 0);
  for (int i = 0; i < model_count; ++i) {
    const Object& m = *models[static_cast<std::size_t>(i)];
    for (const Connection* c : scene.targets(m.id)) {
      if (!c->property.empty()) continue;
      if (auto it = model_index.find(c->parent); it != model_index.end() && it->second != i) {
        parent[static_cast<std::size_t>(i)] = it->second;
        break;
      }
      // Bones that deform a mesh connect to its clusters: they are the skeleton, whatever
      // their model type (3ds Max bones are often Nulls or meshes).
      if (const Object* o = scene.find(c->parent); o && o->class_name == "Deformer" && o->subclass == "Cluster")
        skeletal[static_cast<std::size_t>(i)] = 1;
    }
    if (is_skeleton_type(m.subclass)) skeletal[static_cast<std::size_t>(i)] = 1;
    for (const Connection* c : scene.sources(m.id))
      if (const Object* o = scene.find(c->child); o && o->class_name == "NodeAttribute" && is_skeleton_type(o->subclass))
        skeletal[static_cast<std::size_t>(i)] = 1;
  }
  // A cycle in the parent links (a hostile file) is cut where it closes.
  for (int i = 0; i < model_count; ++i) {
    int steps = 0;
    for (int p = parent[static_cast<std::size_t>(i)]; p >= 0; p = parent[static_cast<std::size_t>(p)])
      if (++steps > model_count || p == i) {
        parent[static_cast<std::size_t>(i)] = -1;
        break;
      }
  }

  // The take.
  const std::vector<Take> takes = list_takes(scene);
  const Take* take = nullptr;
  if (!settings.take.empty()) {
    for (const Take& t : takes)
      if (t.name == settings.take) take = &t;
    if (!take) {
      std::string names;
      for (const Take& t : takes) names += (names.empty() ? "'" : ", '") + printable(t.name) + "'";
      throw Error(ErrorCode::usage,
                  "take '" + printable(settings.take) + "' is not in the file (its takes: " + (names.empty() ? "none" : names) + ")",
                  SourceLocation{file, 0, 0});
    }
  } else if (!takes.empty()) {
    take = &takes.front();
    // The take the file was saved with, where it says.
    if (const Node* section = document.child(nullptr, "Takes"))
      if (const Node* current = document.child(section, "Current"); current && current->property_count > 0) {
        const std::string name = document.text(document.properties(*current)[0]);
        for (const Take& t : takes)
          if (t.name == name) take = &t;
      }
  }
  const auto max_keys = static_cast<std::uint64_t>(std::max(1.0, budget / sizeof(CurveKey)));
  const std::vector<Layer> layers = !take         ? std::vector<Layer>{}
                                    : take->stack ? read_layers(scene, *take->stack)
                                                  : read_legacy_layers(scene, *take->legacy);

  std::set<std::int64_t> animated_models;
  for (const Layer& layer : layers)
    for (const auto& [key, value] : layer.properties) animated_models.insert(key.first);

  // Joints: the skeleton and what it hangs from; a file without one gives its animated
  // models (a prop, a camera rig).
  std::vector<char> kept(static_cast<std::size_t>(model_count), 0);
  bool any = false;
  // A scene with neither (a mesh, a static prop) holds no motion: refused as Assimp's
  // reading refuses it, not read as a one-frame pose of its meshes.
  if (model_count > 0 && animated_models.empty() && std::none_of(skeletal.begin(), skeletal.end(), [](char c) { return c != 0; }))
    fail("no skeleton and no animation in this file (" + std::to_string(model_count) + " models): mtk reads animated skeletons");
  for (int pass = 0; pass < 2 && !any; ++pass)
    for (int i = 0; i < model_count; ++i) {
      const bool take = pass == 0   ? skeletal[static_cast<std::size_t>(i)] != 0
                        : pass == 1 ? animated_models.count(models[static_cast<std::size_t>(i)]->id) != 0
                                    : true;
      if (!take) continue;
      any = true;
      for (int p = i; p >= 0 && !kept[static_cast<std::size_t>(p)]; p = parent[static_cast<std::size_t>(p)])
        kept[static_cast<std::size_t>(p)] = 1;
    }
  if (!any) fail("no skeleton in the file (no Model objects)");

  // Parents before children, siblings in file order.
  std::vector<std::vector<int>> children(static_cast<std::size_t>(model_count));
  std::vector<int> roots;
  for (int i = 0; i < model_count; ++i) {
    if (!kept[static_cast<std::size_t>(i)]) continue;
    if (parent[static_cast<std::size_t>(i)] >= 0)
      children[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])].push_back(i);
    else
      roots.push_back(i);
  }
  std::vector<int> order;
  std::vector<int> depth_of(static_cast<std::size_t>(model_count), 0);
  {
    std::vector<int> pending(roots.rbegin(), roots.rend());
    while (!pending.empty()) {
      const int i = pending.back();
      pending.pop_back();
      order.push_back(i);
      const auto& c = children[static_cast<std::size_t>(i)];
      for (auto it = c.rbegin(); it != c.rend(); ++it) {
        depth_of[static_cast<std::size_t>(*it)] = depth_of[static_cast<std::size_t>(i)] + 1;
        if (depth_of[static_cast<std::size_t>(*it)] > max_skeleton_depth)
          fail("the model hierarchy is deeper than " + std::to_string(max_skeleton_depth) + " levels");
        pending.push_back(*it);
      }
    }
  }
  const int node_count = static_cast<int>(order.size());

  // Every node's static terms (its properties over its template), and its place at rest:
  // the skeleton's size there sets what "does not move" means below.
  std::vector<TransformTerms> terms(static_cast<std::size_t>(node_count));
  std::vector<int> node_parent(static_cast<std::size_t>(node_count), -1);
  std::vector<int> node_of_model(static_cast<std::size_t>(model_count), -1);
  for (int n = 0; n < node_count; ++n) node_of_model[static_cast<std::size_t>(order[static_cast<std::size_t>(n)])] = n;
  for (int n = 0; n < node_count; ++n) {
    const int m = order[static_cast<std::size_t>(n)];
    terms[static_cast<std::size_t>(n)] = transform_terms(models[static_cast<std::size_t>(m)]->properties);
    if (parent[static_cast<std::size_t>(m)] >= 0)
      node_parent[static_cast<std::size_t>(n)] = node_of_model[static_cast<std::size_t>(parent[static_cast<std::size_t>(m)])];
  }
  const auto name_of = [&](int n) { return printable(models[static_cast<std::size_t>(order[static_cast<std::size_t>(n)])]->name); };
  std::vector<WorldTransform> world(static_cast<std::size_t>(node_count));
  std::vector<Vec3> local_scaling(static_cast<std::size_t>(node_count), Vec3::Ones());
  // A node's world transform from its local one and its parent's (placed before it).
  const auto place_in = [&](std::vector<WorldTransform>& world, std::vector<Vec3>& local_scaling, int n, const LocalTransform& local) {
    const int p = node_parent[static_cast<std::size_t>(n)];
    static const WorldTransform origin;
    local_scaling[static_cast<std::size_t>(n)] = local.scaling;
    world[static_cast<std::size_t>(n)] = world_transform(p >= 0 ? world[static_cast<std::size_t>(p)] : origin,
                                                         p >= 0 ? local_scaling[static_cast<std::size_t>(p)] : Vec3::Ones(), local,
                                                         terms[static_cast<std::size_t>(n)].inherit_type);
  };
  const auto place = [&](int n, const LocalTransform& local) { place_in(world, local_scaling, n, local); };
  Eigen::AlignedBox3d extent;
  double largest_scale = 1;
  for (int n = 0; n < node_count; ++n) {
    place(n, local_transform(terms[static_cast<std::size_t>(n)]));
    extent.extend(world[static_cast<std::size_t>(n)].position);
    largest_scale = std::max(largest_scale, world[static_cast<std::size_t>(n)].scale.maxCoeff());
  }
  const double size = extent.diagonal().norm();
  // A millionth of the skeleton: above the float noise of baked curves (Blender keys every
  // bone's location), far below what moves a joint.
  const double still = 1e-6 * (size > 0 && std::isfinite(size) ? size : 1) / (std::isfinite(largest_scale) ? largest_scale : 1);

  // Frames: the stack's span at the frame rate.
  double fps = settings.fps > 0 ? settings.fps : scene.settings().frame_rate;
  if (!(fps > 0)) {
    fps = 30;
    if (!animated_models.empty()) diagnostics.warning(file + ": the file states no frame rate; 30 fps assumed (set one with --opt fps=)");
  }
  double start = 0, stop = 0;
  if (take) {
    if (take->has_span) {
      start = static_cast<double>(take->start), stop = static_cast<double>(take->stop);
    } else if (const auto range = key_range(document, layers, max_keys)) {
      start = range->first, stop = range->second;
    }
  }
  const double frame_ticks = ticks_per_second / fps;
  const double span_frames = (stop - start) / frame_ticks;
  if (!(span_frames >= 0) || span_frames > 1e9) fail("the take's time span is not a usable range");
  // Writers round key and span times to ticks through floats (Blender's last frame ends
  // 1e-4 frames early): a hundredth of a frame still counts as the whole frame.
  const int frames = settings.bind_pose ? 1 : static_cast<int>(std::floor(span_frames + 0.01)) + 1;
  // The bind pose: the bound models' world transforms, the others placed under them.
  std::vector<std::optional<WorldTransform>> bound(static_cast<std::size_t>(node_count));
  if (settings.bind_pose) {
    const auto binds = bind_transforms(scene);
    std::size_t found = 0;
    for (int n = 0; n < node_count; ++n)
      if (auto it = binds.find(models[static_cast<std::size_t>(order[static_cast<std::size_t>(n)])]->id); it != binds.end())
        bound[static_cast<std::size_t>(n)] = it->second, ++found;
    if (found == 0) fail("no bind pose in this file (no BindPose and no skin clusters): read its take, without --opt pose=bind");
  }
  check_motion_budget(frames, node_count, node_count, budget, file, "--opt max_memory=MB");

  // Every animated component sampled at the frames, layers combined in order; what turns
  // out not to change becomes the node's static term. Components are independent: they are
  // read (inflated, decoded) and sampled on several threads.
  std::vector<SampledComponent> sampled_components;
  std::vector<std::vector<std::size_t>> components_of(static_cast<std::size_t>(node_count));
  std::vector<int> animated_slots(static_cast<std::size_t>(node_count), 0);  // a bit per slot that changes
  {
    std::map<std::pair<int, int>, std::vector<std::pair<const Layer*, const AnimatedProperty*>>> by_node_slot;
    for (const Layer& layer : layers)
      for (const auto& [key, property] : layer.properties)
        if (auto it = model_index.find(key.first); it != model_index.end())
          if (const int n = node_of_model[static_cast<std::size_t>(it->second)]; n >= 0)
            by_node_slot[{n, key.second}].push_back({&layer, &property});
    struct Item {
      int node, slot, component;
      const std::vector<std::pair<const Layer*, const AnimatedProperty*>>* entries;
      double constant;
      bool varies = false;
      std::vector<double> values;
      std::vector<float> single_values;
    };
    std::vector<Item> items;
    for (const auto& [node_slot, entries] : by_node_slot)
      for (int k = 0; k < 3; ++k)
        items.push_back(
            {node_slot.first, node_slot.second, k, &entries, term(terms[static_cast<std::size_t>(node_slot.first)], node_slot.second)[k]});
    // What the samples could hold, at most, before any is made.
    check_motion_budget(frames, static_cast<double>(items.size()) / 4, 0, budget, file, "--opt max_memory=MB");
    const auto sample_items = [&](int begin, int end) {
      std::vector<double> combined(static_cast<std::size_t>(frames)), sampled(static_cast<std::size_t>(frames));
      for (int i = begin; i < end; ++i) {
        Item& item = items[static_cast<std::size_t>(i)];
        const int slot = item.slot, k = item.component;
        bool varies = false, single = true, first = true;
        double constant = item.constant;
        for (const auto& entry : *item.entries) {
          const Layer* layer = entry.first;  // named, not bound: lambdas below capture it
          const AnimatedProperty* property = entry.second;
          const Node* curve_node = property->curve[static_cast<std::size_t>(k)];
          double layer_constant = property->has_node_value ? property->node_value[k] : constant;
          bool layer_varies = false;
          if (curve_node) {
            const Curve curve =
                property->legacy ? read_legacy_curve(document, *curve_node, max_keys) : read_curve(document, *curve_node, max_keys);
            single = single && curve.single_precision;
            if (curve.keys.size() > 1) {
              curve.sample(start, frame_ticks, frames, sampled.data());
              layer_varies = true;
            } else if (curve.keys.size() == 1) {
              layer_constant = curve.keys[0].value;
            }
          }
          // The first layer sets the value; later ones add to it (scales multiply) or blend
          // toward theirs by their weight.
          const auto combine = [&](double base, double value) {
            if (first) return value;
            if (layer->blend == 0) return slot == 2 ? base * std::pow(value, layer->weight) : base + layer->weight * value;
            return base + layer->weight * (value - base);
          };
          if (layer_varies || varies) {
            for (int f = 0; f < frames; ++f) {
              const double base = varies ? combined[static_cast<std::size_t>(f)] : constant;
              combined[static_cast<std::size_t>(f)] = combine(base, layer_varies ? sampled[static_cast<std::size_t>(f)] : layer_constant);
            }
            varies = true;
          } else {
            constant = combine(constant, layer_constant);
          }
          first = false;
        }
        if (varies) {
          // Translations: the millionth of the skeleton above; scales: a millionth (float
          // noise of baked curves); rotations: exact to 1e-9 degrees.
          const double tolerance = moves_translation(slot) ? still : slot == 2 ? 1e-6 : 1e-9;
          double deviation = 0;
          for (int f = 1; f < frames; ++f) deviation = std::max(deviation, std::abs(combined[static_cast<std::size_t>(f)] - combined[0]));
          if (!std::isfinite(deviation) || !std::isfinite(combined[0]))
            fail("the curves of '" + name_of(item.node) + "' give a value that is not finite");
          if (deviation <= tolerance) {
            varies = false;
            constant = combined[0];
          }
        }
        if (!std::isfinite(constant)) fail("the curves of '" + name_of(item.node) + "' give a value that is not finite");
        item.constant = constant;
        item.varies = varies;
        if (varies && single)
          item.single_values.assign(combined.begin(), combined.end());
        else if (varies)
          item.values = combined;
      }
    };
    // A thread for every 64 components, within the thread budget.
    const std::size_t parts =
        std::clamp<std::size_t>(items.size() / 64, 1, settings.threads > 0 ? static_cast<std::size_t>(settings.threads) : thread_budget());
    run_parts(parts, [&](std::size_t part) {
      const PartRange r = part_range(items.size(), part, parts);
      sample_items(r.begin, r.end);
    });
    for (Item& item : items) {
      term(terms[static_cast<std::size_t>(item.node)], item.slot)[item.component] = item.constant;
      if (!item.varies) continue;
      SampledComponent component;
      component.node = item.node;
      component.slot = item.slot;
      component.component = item.component;
      component.values = std::move(item.values);
      component.single_values = std::move(item.single_values);
      components_of[static_cast<std::size_t>(item.node)].push_back(sampled_components.size());
      sampled_components.push_back(std::move(component));
      animated_slots[static_cast<std::size_t>(item.node)] |= 1 << item.slot;
    }
  }

  // What makes a node's place against its parent change: a translation term, or a rotation
  // or scaling about a pivot; and a scale that changes above it.
  constexpr int rotation_bit = 1 << 1, scaling_bit = 1 << 2;
  std::vector<char> moves(static_cast<std::size_t>(node_count), 0), scale_changes_above(static_cast<std::size_t>(node_count), 0);
  for (int n = 0; n < node_count; ++n) {
    const int a = animated_slots[static_cast<std::size_t>(n)];
    const TransformTerms& t = terms[static_cast<std::size_t>(n)];
    const bool pivoted = t.rotation_pivot != Vec3::Zero() || t.scaling_pivot != Vec3::Zero() || t.scaling_offset != Vec3::Zero();
    const int p = node_parent[static_cast<std::size_t>(n)];
    const bool above =
        p >= 0 && (scale_changes_above[static_cast<std::size_t>(p)] || (animated_slots[static_cast<std::size_t>(p)] & scaling_bit));
    scale_changes_above[static_cast<std::size_t>(n)] = above;
    moves[static_cast<std::size_t>(n)] =
        (a & ~(rotation_bit | scaling_bit)) != 0 || (pivoted && (a & (rotation_bit | scaling_bit))) || above;
  }

  // The clip's joints: models above the skeleton that never move (a scene's "Armature"
  // null, an axis-conversion root) are folded into it; leaf tips become end sites.
  std::vector<int> joint_of(static_cast<std::size_t>(node_count), -2);  // -1: folded
  std::vector<int> child_count(static_cast<std::size_t>(node_count), 0);
  for (int n = 0; n < node_count; ++n)
    if (node_parent[static_cast<std::size_t>(n)] >= 0) ++child_count[static_cast<std::size_t>(node_parent[static_cast<std::size_t>(n)])];
  for (int n = 0; n < node_count; ++n) {
    const int p = node_parent[static_cast<std::size_t>(n)];
    const bool top = p < 0 || joint_of[static_cast<std::size_t>(p)] == -1;
    if (top && !skeletal[static_cast<std::size_t>(order[static_cast<std::size_t>(n)])] && child_count[static_cast<std::size_t>(n)] > 0 &&
        animated_slots[static_cast<std::size_t>(n)] == 0)
      joint_of[static_cast<std::size_t>(n)] = -1;
  }
  std::vector<char> tip(static_cast<std::size_t>(node_count), 0);
  for (int n = 0; n < node_count; ++n) {
    const int p = node_parent[static_cast<std::size_t>(n)];
    if (p < 0 || joint_of[static_cast<std::size_t>(p)] == -1 || child_count[static_cast<std::size_t>(n)] != 0 ||
        child_count[static_cast<std::size_t>(p)] != 1)
      continue;
    if (moves[static_cast<std::size_t>(n)] ||
        !ends_with_tip_name(models[static_cast<std::size_t>(order[static_cast<std::size_t>(n)])]->name))
      continue;
    tip[static_cast<std::size_t>(n)] = 1;
  }

  Clip clip;
  Skeleton& skeleton = clip.skeleton;
  std::vector<int> node_of_joint;
  for (int n = 0; n < node_count; ++n) {
    if (joint_of[static_cast<std::size_t>(n)] == -1 || tip[static_cast<std::size_t>(n)]) continue;
    const int p = node_parent[static_cast<std::size_t>(n)];
    Joint joint;
    joint.name = models[static_cast<std::size_t>(order[static_cast<std::size_t>(n)])]->name;
    joint.parent = p >= 0 && joint_of[static_cast<std::size_t>(p)] >= 0 ? joint_of[static_cast<std::size_t>(p)] : -1;
    joint_of[static_cast<std::size_t>(n)] = skeleton.size();
    node_of_joint.push_back(n);
    skeleton.joints.push_back(std::move(joint));
  }
  if (skeleton.size() == 0) fail("no joints left in the file's skeleton");
  // Joint names must be unique; FBX names need not be (a LOD group's copies, an empty name).
  {
    std::set<std::string> taken;
    for (Joint& joint : skeleton.joints) {
      if (joint.name.empty()) joint.name = "joint";
      std::string name = joint.name;
      for (int k = 2; !taken.insert(name).second; ++k) name = joint.name + "_" + std::to_string(k);
      joint.name = name;
    }
  }
  const int joint_count = skeleton.size();
  std::vector<int> translated;
  // Rotation channels in each model's order, outermost first as BVH lists them.
  static const std::array<std::array<Channel, 3>, 6> rotation_channels = {{{Channel::rz, Channel::ry, Channel::rx},
                                                                           {Channel::ry, Channel::rz, Channel::rx},
                                                                           {Channel::rx, Channel::rz, Channel::ry},
                                                                           {Channel::rz, Channel::rx, Channel::ry},
                                                                           {Channel::ry, Channel::rx, Channel::rz},
                                                                           {Channel::rx, Channel::ry, Channel::rz}}};
  for (int j = 0; j < joint_count; ++j) {
    const int n = node_of_joint[static_cast<std::size_t>(j)];
    const bool has_track = skeleton[j].parent < 0 || moves[static_cast<std::size_t>(n)];
    if (has_track) {
      translated.push_back(j);
      skeleton[j].channels = {Channel::tx, Channel::ty, Channel::tz};
    }
    for (Channel c : rotation_channels[static_cast<std::size_t>(terms[static_cast<std::size_t>(n)].rotation_order % 6)])
      skeleton[j].channels.push_back(c);
  }

  // Frame by frame: each node's terms at the frame, its world transform, and the joints'
  // rotations and translations against their parents, in Y up.
  const Mat3 axes = axis_conversion(scene.settings());
  const bool axes_identity = axes == Mat3::Identity();
  Motion& motion = clip.motion;
  motion = Motion(frames, joint_count, fps, translated);
  std::vector<RotationSpace> spaces(static_cast<std::size_t>(node_count));
  std::vector<LocalTransform> still_local(static_cast<std::size_t>(node_count));
  constexpr int pre_post_bits = (1 << 3) | (1 << 4);
  for (int n = 0; n < node_count; ++n) {
    spaces[static_cast<std::size_t>(n)] = rotation_space(terms[static_cast<std::size_t>(n)]);
    still_local[static_cast<std::size_t>(n)] = local_transform(terms[static_cast<std::size_t>(n)], spaces[static_cast<std::size_t>(n)]);
  }
  const auto frames_of = [&](int begin, int end) {
    std::vector<WorldTransform> world(static_cast<std::size_t>(node_count));
    std::vector<Vec3> local_scaling(static_cast<std::size_t>(node_count), Vec3::Ones());
    std::vector<Quat> orientation(static_cast<std::size_t>(node_count));
    std::vector<Vec3> position(static_cast<std::size_t>(node_count));
    for (int f = begin; f < end; ++f) {
      for (int n = 0; n < node_count; ++n) {
        if (const auto& b = bound[static_cast<std::size_t>(n)]; b) {
          world[static_cast<std::size_t>(n)] = *b;
          local_scaling[static_cast<std::size_t>(n)] = terms[static_cast<std::size_t>(n)].scaling;
        } else if (settings.bind_pose || components_of[static_cast<std::size_t>(n)].empty()) {
          place_in(world, local_scaling, n, still_local[static_cast<std::size_t>(n)]);
        } else {
          TransformTerms t = terms[static_cast<std::size_t>(n)];
          for (std::size_t c : components_of[static_cast<std::size_t>(n)])
            term(t, sampled_components[c].slot)[sampled_components[c].component] = sampled_components[c].at(f);
          place_in(world, local_scaling, n,
                   (animated_slots[static_cast<std::size_t>(n)] & pre_post_bits) ? local_transform(t)
                                                                                 : local_transform(t, spaces[static_cast<std::size_t>(n)]));
        }
        const WorldTransform& w = world[static_cast<std::size_t>(n)];
        position[static_cast<std::size_t>(n)] = axes_identity ? w.position : Vec3(axes * w.position);
        orientation[static_cast<std::size_t>(n)] =
            axes_identity ? w.rotation : Quat(axes * w.rotation.toRotationMatrix() * axes.transpose());
      }
      for (int j = 0; j < joint_count; ++j) {
        const int n = node_of_joint[static_cast<std::size_t>(j)];
        const int pj = skeleton[j].parent;
        Vec3 local;
        if (pj < 0) {
          motion.rotation(f, j) = orientation[static_cast<std::size_t>(n)].normalized();
          local = position[static_cast<std::size_t>(n)];
        } else {
          const int pn = node_of_joint[static_cast<std::size_t>(pj)];
          const Quat inverse = orientation[static_cast<std::size_t>(pn)].conjugate();
          motion.rotation(f, j) = (inverse * orientation[static_cast<std::size_t>(n)]).normalized();
          local = inverse * (position[static_cast<std::size_t>(n)] - position[static_cast<std::size_t>(pn)]);
        }
        if (!local.allFinite() || !motion.rotation(f, j).coeffs().allFinite())
          fail("model '" + name_of(n) + "' has a transform that is not finite at frame " + std::to_string(f));
        if (const int track = motion.track_of(j); track >= 0)
          motion.translation(f, track) = local;
        else if (f == 0)
          skeleton[j].offset = local;
      }
      if (f == 0)
        for (int n = 0; n < node_count; ++n)
          if (tip[static_cast<std::size_t>(n)]) {
            const int pn = node_parent[static_cast<std::size_t>(n)];
            skeleton[joint_of[static_cast<std::size_t>(pn)]].end_site =
                orientation[static_cast<std::size_t>(pn)].conjugate() *
                (position[static_cast<std::size_t>(n)] - position[static_cast<std::size_t>(pn)]);
          }
    }
  };
  // Frames are independent: a thread for every 256, within the thread budget.
  const std::size_t frame_parts =
      std::clamp<std::size_t>(static_cast<std::size_t>(frames) * static_cast<std::size_t>(node_count) / 8192, 1,
                              settings.threads > 0 ? static_cast<std::size_t>(settings.threads) : thread_budget());
  run_parts(frame_parts, [&](std::size_t part) {
    const PartRange r = part_range(static_cast<std::size_t>(frames), part, frame_parts);
    frames_of(r.begin, r.end);
  });
  for (int j : translated) skeleton[j].offset = motion.translation(0, motion.track_of(j));

  Metadata& meta = clip.metadata;
  meta.source_path = source.path() ? source.path()->string() : std::string();
  meta.source_format = "fbx";
  meta.name = take && !take->name.empty() ? take->name : std::filesystem::path(file).stem().string();
  meta.up = UpAxis::y;
  if (settings.unit != "auto" && !settings.unit.empty()) {
    const auto unit = parse_length_unit(settings.unit);
    if (!unit)
      throw Error(ErrorCode::usage, "unit must be m, cm, mm, in, ft, cmu, auto or a number of metres, got '" + settings.unit + "'");
    meta.metres_per_unit = unit->metres;
    meta.unit_name = unit->name;
  } else {
    meta.metres_per_unit = scene.settings().unit_scale_factor * 0.01;  // FBX: centimetres per unit
    meta.unit_name = length_unit_name(meta.metres_per_unit);
  }
  if (!takes.empty()) {
    std::string list;
    for (const Take& t : takes)
      list += (list.empty() ? "" : ", ") + t.name +
              (t.has_span ? " (" + seconds_text(static_cast<double>(t.stop - t.start) / ticks_per_second) + ")" : "");
    meta.properties.emplace_back("takes", list);
    meta.properties.emplace_back("take", take->name);
  }
  meta.properties.emplace_back("fbx version", std::to_string(document.version()) + (document.binary() ? " binary" : " ascii"));
  return clip;
}

}  // namespace mtk::fbx
