#include "fbx.hpp"
#include "fbx_binary.hpp"

#include <mtk/detail/parallel.hpp>
#include <mtk/error.hpp>
#include <mtk/fk.hpp>
#include <mtk/math.hpp>
#include <mtk/ops/key_reduction.hpp>
#include <mtk/render/body_mesh.hpp>
#include <mtk/threads.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>

namespace mtk::fbx {

namespace {

constexpr std::int64_t ticks_per_second = 46186158000;  // FBX time (KTime) unit

// FBX's rotation orders, named by the axis applied first: "XYZ" is Rz * Ry * Rx.
constexpr std::array<const char*, 6> rotation_orders = {"XYZ", "XZY", "YZX", "YXZ", "ZXY", "ZYX"};

// How a joint's rotation becomes FBX Euler angles: its channels' own order when they are
// three different axes in the plain frame (a BVH joint's curves then hold its channel
// values), else XYZ of the whole local rotation.
struct EulerPlan {
  int order = 0;                          // index into rotation_orders
  std::array<Axis, 3> outermost_first{};  // the three axes as decompose_rotation_track takes them
  std::array<int, 3> slot_of_axis{};      // where axis x, y, z sits in its angles
};

EulerPlan plan_euler(const Joint& joint) {
  std::vector<Axis> axes;
  for (Channel c : joint.channels)
    if (is_rotation(c)) axes.push_back(channel_axis(c));
  const bool plain = joint.channel_frame.coeffs().isApprox(Quat::Identity().coeffs(), 1e-12);
  const bool three = axes.size() == 3 && axes[0] != axes[1] && axes[1] != axes[2] && axes[0] != axes[2];
  std::string applied = "XYZ";
  if (plain && three) {
    if (joint.composition == RotationComposition::first_outermost) std::reverse(axes.begin(), axes.end());
    applied.clear();
    for (Axis a : axes) applied += static_cast<char>('X' + static_cast<int>(a));
  }
  EulerPlan plan;
  for (int k = 0; k < 6; ++k)
    if (applied == rotation_orders[static_cast<std::size_t>(k)]) plan.order = k;
  for (int k = 0; k < 3; ++k) {  // applied[0] is innermost
    const int axis = applied[static_cast<std::size_t>(k)] - 'X';
    plan.outermost_first[static_cast<std::size_t>(2 - k)] = static_cast<Axis>(axis);
    plan.slot_of_axis[static_cast<std::size_t>(axis)] = 2 - k;
  }
  return plan;
}

// The frame rates FBX names (its TimeMode enum); others are "custom" with the rate given.
int time_mode(double fps) {
  static const std::array<std::pair<double, int>, 10> named = {
      {{120, 1}, {100, 2}, {60, 3}, {50, 4}, {48, 5}, {30, 6}, {24, 11}, {1000, 12}, {96, 15}, {72, 16}}};
  for (const auto& [rate, mode] : named)
    if (fps == rate) return mode;
  return 14;
}

class Document {
 public:
  explicit Document(RecordWriter& w) : w_(w) {}

  std::int64_t new_id() { return next_id_++; }

  // P: name, type, label, flags, values...
  template <class... Values>
  void property(const char* name, const char* type, const char* label, const char* flags, const Values&... values) {
    w_.node("P", name, type, label, flags, values...);
  }

  void connect(std::int64_t child, std::int64_t parent) { links_.push_back({child, parent, ""}); }
  void connect(std::int64_t child, std::int64_t parent, std::string property) { links_.push_back({child, parent, std::move(property)}); }

  void write_connections() {
    w_.begin("Connections");
    for (const Link& link : links_) {
      w_.begin("C");
      w_.add_string(link.property.empty() ? "OO" : "OP");
      w_.add_int64(link.child);
      w_.add_int64(link.parent);
      if (!link.property.empty()) w_.add_string(link.property);
      w_.end();
    }
    w_.end();
  }

 private:
  struct Link {
    std::int64_t child, parent;
    std::string property;
  };
  RecordWriter& w_;
  std::int64_t next_id_ = 1000000;
  std::vector<Link> links_;
};

std::string object_name(const std::string& name, const char* kind) { return name + std::string("\0\1", 2) + kind; }

// Closes a Model left open in its Properties70: the shading and culling every model states.
void end_model(RecordWriter& w) {
  w.end();  // Properties70
  w.begin("Shading");
  w.add_bool(true);
  w.end();
  w.node("Culling", "CullingOff");
  w.end();
}

// A 4x4 translation as FBX stores matrices (column-major: the translation last).
std::array<double, 16> translation_matrix(const Vec3& t) { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, t.x(), t.y(), t.z(), 1}; }

// The body as FBX skins a mesh: a Mesh model with its Geometry (triangles, normals per
// vertex), a Skin deformer on the geometry and one Cluster per bone that holds vertices
// (their indices, weight 1; Transform and TransformLink: the bone's bind transform and its
// inverse), and a BindPose naming every bind transform.
void write_body(RecordWriter& w, Document& doc, const BodyMesh& body, const std::vector<std::vector<std::int32_t>>& vertices_of,
                const Skeleton& skeleton, const std::vector<Vec3>& rest, const std::vector<std::int64_t>& model_ids) {
  const std::int64_t geometry = doc.new_id(), mesh_model = doc.new_id(), skin = doc.new_id(), pose = doc.new_id();
  std::vector<double> positions(body.positions.begin(), body.positions.end()), normals(body.normals.begin(), body.normals.end());
  // Polygon vertex indices: the last corner of each polygon is stored as -(index + 1).
  std::vector<std::int32_t> polygon_vertices;
  polygon_vertices.reserve(body.indices.size());
  for (std::size_t i = 0; i < body.indices.size(); ++i) {
    const auto index = static_cast<std::int32_t>(body.indices[i]);
    polygon_vertices.push_back(i % 3 == 2 ? -index - 1 : index);
  }
  w.begin("Geometry");
  w.add_int64(geometry);
  w.add_string(object_name("body", "Geometry"));
  w.add_string("Mesh");
  w.begin("Properties70");
  w.scope();
  w.end();
  w.node("GeometryVersion", std::int32_t{124});
  w.array_node("Vertices", std::span<const double>(positions));
  w.array_node("PolygonVertexIndex", std::span<const std::int32_t>(polygon_vertices));
  w.begin("LayerElementNormal");
  w.add_int32(0);
  w.node("Version", std::int32_t{101});
  w.node("Name", "");
  w.node("MappingInformationType", "ByVertice");
  w.node("ReferenceInformationType", "Direct");
  w.array_node("Normals", std::span<const double>(normals));
  w.end();
  w.begin("Layer");
  w.add_int32(0);
  w.node("Version", std::int32_t{100});
  w.begin("LayerElement");
  w.node("Type", "LayerElementNormal");
  w.node("TypedIndex", std::int32_t{0});
  w.end();
  w.end();
  w.end();

  w.begin("Model");
  w.add_int64(mesh_model);
  w.add_string(object_name("body", "Model"));
  w.add_string("Mesh");
  w.node("Version", std::int32_t{232});
  w.begin("Properties70");
  w.scope();
  end_model(w);
  doc.connect(geometry, mesh_model);
  doc.connect(mesh_model, 0);

  w.begin("Deformer");
  w.add_int64(skin);
  w.add_string(object_name("body", "Deformer"));
  w.add_string("Skin");
  w.node("Version", std::int32_t{101});
  w.node("Link_DeformAcuracy", 50.0);
  w.end();
  doc.connect(skin, geometry);
  for (int j = 0; j < skeleton.size(); ++j) {
    const auto& indices = vertices_of[static_cast<std::size_t>(j)];
    if (indices.empty()) continue;
    const std::int64_t cluster = doc.new_id();
    const std::vector<double> weights(indices.size(), 1.0);
    const Vec3& at = rest[static_cast<std::size_t>(j)];
    const std::array<double, 16> link = translation_matrix(at), inverse = translation_matrix(-at);
    w.begin("Deformer");
    w.add_int64(cluster);
    w.add_string(object_name(skeleton[j].name, "SubDeformer"));
    w.add_string("Cluster");
    w.node("Version", std::int32_t{100});
    w.node("UserData", "", "");
    w.array_node("Indexes", std::span<const std::int32_t>(indices));
    w.array_node("Weights", std::span<const double>(weights));
    w.array_node("Transform", std::span<const double>(inverse));
    w.array_node("TransformLink", std::span<const double>(link));
    w.end();
    doc.connect(cluster, skin);
    doc.connect(model_ids[static_cast<std::size_t>(j)], cluster);
  }

  w.begin("Pose");
  w.add_int64(pose);
  w.add_string(object_name("body", "Pose"));
  w.add_string("BindPose");
  w.node("Type", "BindPose");
  w.node("Version", std::int32_t{100});
  w.node("NbPoseNodes", std::int32_t{skeleton.size() + 1});
  auto pose_node = [&](std::int64_t node, const Vec3& at) {
    const std::array<double, 16> matrix = translation_matrix(at);
    w.begin("PoseNode");
    w.node("Node", node);
    w.array_node("Matrix", std::span<const double>(matrix));
    w.end();
  };
  pose_node(mesh_model, Vec3::Zero());
  for (int j = 0; j < skeleton.size(); ++j) pose_node(model_ids[static_cast<std::size_t>(j)], rest[static_cast<std::size_t>(j)]);
  w.end();
}

}  // namespace

void write(const Clip& clip, std::ostream& out, Diagnostics& diagnostics, const WriteSettings& settings) {
  // Names are "Name\0\1Class" in binary FBX and quoted in ASCII: a NUL or a line break in a
  // name would split it, and FBX tools expect UTF-8.
  const auto clean = [](const std::string& name) { return replace_control_characters(valid_utf8(name)); };
  const Skeleton named = with_writable_names(clip.skeleton, clean, "FBX", diagnostics);
  const Skeleton& skeleton = named;
  const std::string take = clean(clip.metadata.name);
  const Motion& motion = clip.motion;
  const int frames = motion.frame_count(), joints = skeleton.size();
  // Readers take a curve without keys for a broken file.
  if (frames == 0) throw Error(ErrorCode::bad_input, "the clip has no frames to animate");
  const double rate = motion.frame_rate;
  std::vector<std::int64_t> times(static_cast<std::size_t>(frames));
  for (int f = 0; f < frames; ++f) times[static_cast<std::size_t>(f)] = std::llround(f * (static_cast<double>(ticks_per_second) / rate));
  const std::int64_t stop = times.back();

  BinaryWriter binary;
  AsciiWriter ascii;
  RecordWriter& w = settings.ascii ? static_cast<RecordWriter&>(ascii) : binary;
  {
    // The curves are nearly all of the file: per key a time (8 bytes) and a float (4) in
    // binary, some 10 and 13 characters in ASCII; three curves per animated property.
    std::size_t curves = 0;
    for (int j = 0; j < joints; ++j) curves += motion.track_of(j) >= 0 ? 6 : 3;
    const std::size_t per_key = settings.ascii ? 24 : 12;
    w.reserve(curves * (static_cast<std::size_t>(frames) * per_key + 512) + static_cast<std::size_t>(joints) * 4096 + (1u << 16));
  }
  Document doc(w);

  w.begin("FBXHeaderExtension");
  w.node("FBXHeaderVersion", std::int32_t{1003});
  w.node("FBXVersion", static_cast<std::int32_t>(RecordWriter::version));
  w.node("Creator", "mtk");
  w.end();
  w.node("Creator", "mtk");

  // Y up: front +Z, X to the side. Z up: front -Y (as Blender writes Z-up scenes).
  const bool z_up = clip.metadata.up == UpAxis::z;
  w.begin("GlobalSettings");
  w.node("Version", std::int32_t{1000});
  w.begin("Properties70");
  doc.property("UpAxis", "int", "Integer", "", std::int32_t{z_up ? 2 : 1});
  doc.property("UpAxisSign", "int", "Integer", "", std::int32_t{1});
  doc.property("FrontAxis", "int", "Integer", "", std::int32_t{z_up ? 1 : 2});
  doc.property("FrontAxisSign", "int", "Integer", "", std::int32_t{z_up ? -1 : 1});
  doc.property("CoordAxis", "int", "Integer", "", std::int32_t{0});
  doc.property("CoordAxisSign", "int", "Integer", "", std::int32_t{1});
  // FBX lengths are in centimetres times this factor.
  doc.property("UnitScaleFactor", "double", "Number", "", clip.metadata.metres_per_unit * 100.0);
  doc.property("OriginalUnitScaleFactor", "double", "Number", "", clip.metadata.metres_per_unit * 100.0);
  doc.property("TimeMode", "enum", "", "", std::int32_t{time_mode(rate)});
  doc.property("CustomFrameRate", "double", "Number", "", rate);
  doc.property("TimeSpanStart", "KTime", "Time", "", std::int64_t{0});
  doc.property("TimeSpanStop", "KTime", "Time", "", stop);
  w.end();
  w.end();

  // Ids: every model, its attribute, then the animation objects.
  std::vector<std::int64_t> model_ids(static_cast<std::size_t>(joints)), attribute_ids(static_cast<std::size_t>(joints));
  for (int j = 0; j < joints; ++j) {
    model_ids[static_cast<std::size_t>(j)] = doc.new_id();
    attribute_ids[static_cast<std::size_t>(j)] = doc.new_id();
  }
  const std::int64_t stack_id = doc.new_id(), layer_id = doc.new_id();
  std::vector<EulerPlan> plans;
  for (const Joint& joint : skeleton.joints) plans.push_back(plan_euler(joint));
  const int translated = static_cast<int>(motion.translated_joints().size());
  const int curve_nodes = joints + translated, curves = 3 * curve_nodes;
  int end_sites = 0;
  for (const Joint& joint : skeleton.joints) end_sites += joint.end_site ? 1 : 0;

  // The body: boxes in the rest pose (the bind pose: every joint's bind transform is a
  // translation to its rest position), each vertex bound to one joint.
  const std::vector<Vec3> rest = rest_positions(skeleton);
  BodyMesh body;
  std::vector<std::vector<std::int32_t>> vertices_of(static_cast<std::size_t>(joints));
  int clusters = 0;
  if (settings.body) {
    double height = rest_height(skeleton, clip.metadata.up);
    if (!(height > 1e-6)) height = 1.0;  // all joints on one point: boxes for a 1 m figure
    body = body_mesh(skeleton, rest, height);
    for (int v = 0; v < body.vertex_count(); ++v) vertices_of[body.joints[static_cast<std::size_t>(v)]].push_back(v);
    for (const auto& v : vertices_of) clusters += v.empty() ? 0 : 1;
  }
  const int meshes = settings.body ? 1 : 0;

  w.begin("Definitions");
  w.node("Version", std::int32_t{100});
  w.node("Count", std::int32_t{1 + 2 * (joints + end_sites) + 2 + curve_nodes + curves + meshes * (3 + clusters + 1)});
  std::vector<std::pair<const char*, int>> types{{"GlobalSettings", 1},
                                                 {"Model", joints + end_sites + meshes},
                                                 {"NodeAttribute", joints + end_sites},
                                                 {"AnimationStack", 1},
                                                 {"AnimationLayer", 1},
                                                 {"AnimationCurveNode", curve_nodes},
                                                 {"AnimationCurve", curves}};
  if (settings.body) types.insert(types.end(), {{"Geometry", 1}, {"Deformer", 1 + clusters}, {"Pose", 1}});
  for (const auto& [type, count] : types) {
    w.begin("ObjectType");
    w.add_string(type);
    w.node("Count", std::int32_t{count});
    w.end();
  }
  w.end();

  w.begin("Objects");
  // A bone: its LimbNode attribute, then its Model, left open inside Properties70 for the
  // caller's properties (close both with two end()s).
  auto begin_limb = [&](std::int64_t model, std::int64_t attribute, const std::string& name) {
    w.begin("NodeAttribute");
    w.add_int64(attribute);
    w.add_string(object_name(name, "NodeAttribute"));
    w.add_string("LimbNode");
    w.node("TypeFlags", "Skeleton");
    w.end();
    doc.connect(attribute, model);
    w.begin("Model");
    w.add_int64(model);
    w.add_string(object_name(name, "Model"));
    w.add_string("LimbNode");
    w.node("Version", std::int32_t{232});
    w.begin("Properties70");
  };
  for (int j = 0; j < joints; ++j) {
    const Joint& joint = skeleton[j];
    const auto jj = static_cast<std::size_t>(j);
    begin_limb(model_ids[jj], attribute_ids[jj], joint.name);
    doc.property("RotationOrder", "enum", "", "", std::int32_t{plans[jj].order});
    doc.property("RotationActive", "bool", "", "", std::int32_t{1});
    doc.property("InheritType", "enum", "", "", std::int32_t{1});
    doc.property("DefaultAttributeIndex", "int", "Integer", "", std::int32_t{0});
    // The rest pose: the offset, no rotation. The curves animate both.
    doc.property("Lcl Translation", "Lcl Translation", "", "A", joint.offset.x(), joint.offset.y(), joint.offset.z());
    doc.property("Lcl Rotation", "Lcl Rotation", "", "A", 0.0, 0.0, 0.0);
    doc.property("Lcl Scaling", "Lcl Scaling", "", "A", 1.0, 1.0, 1.0);
    end_model(w);
    doc.connect(model_ids[jj], joint.parent < 0 ? 0 : model_ids[static_cast<std::size_t>(joint.parent)]);
  }
  // End Sites as unanimated leaf bones "<joint>_end", as Blender writes bone tails: readers
  // get the last bones' lengths.
  std::vector<std::string> taken;
  for (const Joint& joint : skeleton.joints) taken.push_back(joint.name);
  for (int j = 0; j < joints; ++j) {
    const Joint& joint = skeleton[j];
    if (!joint.end_site) continue;
    const std::int64_t model = doc.new_id(), attribute = doc.new_id();
    const std::string name = unique_tip_name(joint.name, taken);
    begin_limb(model, attribute, name);
    const Vec3& tip = *joint.end_site;
    doc.property("Lcl Translation", "Lcl Translation", "", "A", tip.x(), tip.y(), tip.z());
    w.end();
    w.end();
    doc.connect(model, model_ids[static_cast<std::size_t>(j)]);
  }

  if (settings.body) write_body(w, doc, body, vertices_of, skeleton, rest, model_ids);

  w.begin("AnimationStack");
  w.add_int64(stack_id);
  w.add_string(object_name(take.empty() ? "Take 001" : take, "AnimStack"));
  w.add_string("");
  w.begin("Properties70");
  doc.property("LocalStart", "KTime", "Time", "", std::int64_t{0});
  doc.property("LocalStop", "KTime", "Time", "", stop);
  doc.property("ReferenceStart", "KTime", "Time", "", std::int64_t{0});
  doc.property("ReferenceStop", "KTime", "Time", "", stop);
  w.end();
  w.end();
  w.begin("AnimationLayer");
  w.add_int64(layer_id);
  w.add_string(object_name("BaseLayer", "AnimLayer"));
  w.add_string("");
  w.scope();
  w.end();
  doc.connect(layer_id, stack_id);

  // One curve node per animated property, three curves under it; values as float, as FBX
  // curves store them.
  const std::int32_t linear_interpolation = 0x4;
  auto write_curve = [&](std::int64_t node, const char* component, const std::vector<float>& keys,
                         const std::vector<std::int64_t>& key_times) {
    const std::int64_t id = doc.new_id();
    w.begin("AnimationCurve");
    w.add_int64(id);
    w.add_string(object_name("", "AnimCurve"));
    w.add_string("");
    w.node("Default", static_cast<double>(keys.front()));
    w.node("KeyVer", std::int32_t{4009});
    w.array_node("KeyTime", std::span<const std::int64_t>(key_times));
    w.array_node("KeyValueFloat", std::span<const float>(keys));
    const std::array<std::int32_t, 1> flags{linear_interpolation}, counts{static_cast<std::int32_t>(keys.size())};
    const std::array<float, 4> data{0, 0, 0, 0};
    w.array_node("KeyAttrFlags", std::span<const std::int32_t>(flags));
    w.array_node("KeyAttrDataFloat", std::span<const float>(data));
    w.array_node("KeyAttrRefCount", std::span<const std::int32_t>(counts));
    w.end();
    doc.connect(id, node, std::string("d|") + component);
  };
  // `kept`: the frames the curves key (null: every frame).
  auto write_curve_node = [&](const char* name, const char* property, int joint, const Vec3& first,
                              const std::array<std::vector<float>, 3>& tracks, const std::vector<int>* kept) {
    std::vector<std::int64_t> key_times;
    std::array<std::vector<float>, 3> keyed;
    if (kept) {
      for (int f : *kept) {
        key_times.push_back(times[static_cast<std::size_t>(f)]);
        for (int a = 0; a < 3; ++a)
          keyed[static_cast<std::size_t>(a)].push_back(tracks[static_cast<std::size_t>(a)][static_cast<std::size_t>(f)]);
      }
    }
    const std::vector<std::int64_t>& written_times = kept ? key_times : times;
    const std::array<std::vector<float>, 3>& written = kept ? keyed : tracks;
    const std::int64_t id = doc.new_id();
    w.begin("AnimationCurveNode");
    w.add_int64(id);
    w.add_string(object_name(name, "AnimCurveNode"));
    w.add_string("");
    w.begin("Properties70");
    doc.property("d|X", "Number", "", "A", first.x());
    doc.property("d|Y", "Number", "", "A", first.y());
    doc.property("d|Z", "Number", "", "A", first.z());
    w.end();
    w.end();
    doc.connect(id, layer_id);
    doc.connect(id, model_ids[static_cast<std::size_t>(joint)], property);
    for (int a = 0; a < 3; ++a) write_curve(id, a == 0 ? "X" : a == 1 ? "Y" : "Z", written[static_cast<std::size_t>(a)], written_times);
  };

  // The curves' values, joint by joint on the thread budget (the Euler solve is most of
  // the cost), then written in order.
  std::vector<std::array<std::vector<float>, 3>> rotation_curves(static_cast<std::size_t>(joints)),
      translation_curves(static_cast<std::size_t>(joints));
  // A thread's joints at once: their Euler solves run interleaved, each reading its column
  // of the motion in place (decompose_rotation_tracks).
  auto solve_joints = [&](std::span<const int> group) {
    std::vector<std::vector<double>> angles(group.size());
    std::vector<EulerTrack> curves(group.size());
    for (std::size_t g = 0; g < group.size(); ++g) {
      angles[g].resize(3 * static_cast<std::size_t>(frames));
      curves[g] = EulerTrack{&motion.rotation(0, group[g]),
                             static_cast<std::size_t>(frames),
                             static_cast<std::size_t>(joints),
                             plans[static_cast<std::size_t>(group[g])].outermost_first,
                             angles[g],
                             {}};
    }
    decompose_rotation_tracks(curves);  // three distinct axes express every rotation
    for (std::size_t g = 0; g < group.size(); ++g) {
      const int j = group[g];
      const EulerPlan& plan = plans[static_cast<std::size_t>(j)];
      auto& rotation = rotation_curves[static_cast<std::size_t>(j)];
      for (auto& r : rotation) r.resize(static_cast<std::size_t>(frames));
      for (int f = 0; f < frames; ++f)
        for (int a = 0; a < 3; ++a)
          rotation[static_cast<std::size_t>(a)][static_cast<std::size_t>(f)] = static_cast<float>(radians_to_degrees(
              angles[g][3 * static_cast<std::size_t>(f) + static_cast<std::size_t>(plan.slot_of_axis[static_cast<std::size_t>(a)])]));
      if (motion.track_of(j) < 0) continue;
      auto& translation = translation_curves[static_cast<std::size_t>(j)];
      for (auto& t : translation) t.resize(static_cast<std::size_t>(frames));
      for (int f = 0; f < frames; ++f) {
        const Vec3 t = local_translation(skeleton, motion, f, j);
        for (int a = 0; a < 3; ++a) translation[static_cast<std::size_t>(a)][static_cast<std::size_t>(f)] = static_cast<float>(t[a]);
      }
    }
  };
  // Threads pay off from some ten thousand joint-frames on.
  const std::size_t parts = std::clamp<std::size_t>(static_cast<std::size_t>(frames) * static_cast<std::size_t>(joints) / 10000, 1,
                                                    std::min<std::size_t>(thread_budget(), static_cast<std::size_t>(joints)));
  run_parts(parts, [&](std::size_t part) {
    std::vector<int> mine;
    for (int j = static_cast<int>(part); j < joints; j += static_cast<int>(parts)) mine.push_back(j);
    solve_joints(mine);
  });
  // Reduced keys: between two kept frames an FBX reader interpolates each Euler curve
  // linearly, so the reduction measures that, from the angles as written.
  std::optional<KeyReduction> keys;
  if (settings.reduce_tolerance > 0) {
    const RotationBetween between = [&](int j, int a, int b, int f) {
      const EulerPlan& plan = plans[static_cast<std::size_t>(j)];
      const auto& curve = rotation_curves[static_cast<std::size_t>(j)];
      const double u = static_cast<double>(f - a) / (b - a);
      std::array<double, 3> radians{};
      for (int axis = 0; axis < 3; ++axis) {
        const auto& c = curve[static_cast<std::size_t>(axis)];
        const double degrees = (1 - u) * c[static_cast<std::size_t>(a)] + u * c[static_cast<std::size_t>(b)];
        radians[static_cast<std::size_t>(plan.slot_of_axis[static_cast<std::size_t>(axis)])] = degrees * (std::numbers::pi / 180.0);
      }
      return compose_rotation(plan.outermost_first, radians);
    };
    keys = reduce_keys(skeleton, motion, settings.reduce_tolerance / clip.metadata.metres_per_unit, between);
  }
  for (int j = 0; j < joints; ++j) {
    const auto& rotation = rotation_curves[static_cast<std::size_t>(j)];
    const Vec3 first_rotation(rotation[0][0], rotation[1][0], rotation[2][0]);
    write_curve_node("R", "Lcl Rotation", j, first_rotation, rotation, keys ? &keys->rotation_keys[static_cast<std::size_t>(j)] : nullptr);
    if (motion.track_of(j) >= 0) {
      const Vec3 first = local_translation(skeleton, motion, 0, j);
      write_curve_node("T", "Lcl Translation", j, first, translation_curves[static_cast<std::size_t>(j)],
                       keys ? &keys->translation_keys[static_cast<std::size_t>(motion.track_of(j))] : nullptr);
    }
  }
  w.end();  // Objects

  doc.write_connections();

  w.begin("Takes");
  w.node("Current", "");
  w.end();

  const std::string& bytes = w.finish();
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace mtk::fbx
