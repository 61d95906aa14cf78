#pragma once
// The object graph of an FBX document: objects by id with their class, subclass and
// properties (each falling back to the type's template in Definitions, as the FBX SDK
// does), the connections between them, and the global settings (unit, axes, frame rate).
// 7.x files name objects by a 64-bit id; 6.x files by "Class::Name", which become ids here.

#include "fbx_document.hpp"

#include <mtk/math.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace mtk::fbx {

// The properties of one object: its own Properties70 (or 6.x Properties60) over the
// template of its type.
class PropertyTable {
 public:
  PropertyTable() = default;
  PropertyTable(const Document& document, const Node* own, const PropertyTable* fallback);

  bool has(std::string_view name) const;
  // The values after the name, type, label and flags; empty when the property is absent.
  std::span<const Property> values(std::string_view name) const;
  double number(std::string_view name, double otherwise) const;
  Vec3 vec3(std::string_view name, const Vec3& otherwise) const;
  std::string text(std::string_view name, std::string otherwise = {}) const;

 private:
  const Document* document_ = nullptr;
  std::unordered_map<std::string_view, std::span<const Property>> own_;
  const PropertyTable* fallback_ = nullptr;
};

struct Object {
  std::int64_t id = 0;
  std::string name;        // "Hips" of "Hips\0\1Model" (binary) or "Model::Hips" (ASCII)
  std::string class_name;  // the record's name: Model, NodeAttribute, AnimationCurve...
  std::string subclass;    // its type string: LimbNode, Null, Mesh, Cluster...
  const Node* node = nullptr;
  PropertyTable properties;
};

struct Connection {
  std::int64_t child = 0, parent = 0;
  std::string property;  // OP connections: the parent's property the child drives ("d|X", "Lcl Rotation")
};

struct GlobalSettings {
  int up_axis = 1, up_sign = 1, front_axis = 2, front_sign = 1, coord_axis = 0, coord_sign = 1;
  double unit_scale_factor = 1;  // centimetres per file unit
  double frame_rate = 0;         // from TimeMode (or CustomFrameRate); 0 when the file names none
  std::int64_t time_span_start = 0, time_span_stop = 0;
  bool has_time_span = false;
};

class Scene {
 public:
  explicit Scene(const Document& document);

  const Document& document() const { return document_; }
  const GlobalSettings& settings() const { return settings_; }

  const Object* find(std::int64_t id) const;
  // A 6.x object by its "Class::Name", as takes and connections name it; null if none.
  const Object* find_named(const std::string& key) const;
  // Objects of a class (Model, AnimationStack...), in file order.
  std::vector<const Object*> of_class(std::string_view class_name) const;
  // What connects to `parent` (its children, curve nodes, curves...), and to what `child`
  // connects, each with the connection's property.
  const std::vector<const Connection*>& sources(std::int64_t parent) const;
  const std::vector<const Connection*>& targets(std::int64_t child) const;

 private:
  void read_templates();
  void read_objects();
  void read_connections();
  void read_settings();
  std::int64_t id_of_name(const std::string& key);

  const Document& document_;
  std::vector<Object> objects_;
  std::unordered_map<std::int64_t, std::size_t> by_id_;
  std::unordered_map<std::string, std::int64_t> name_ids_;  // 6.x "Class::Name" -> id
  std::unordered_map<std::string, PropertyTable> templates_;
  std::vector<Connection> connections_;
  std::unordered_map<std::int64_t, std::vector<const Connection*>> sources_, targets_;
  GlobalSettings settings_;
};

}  // namespace mtk::fbx
