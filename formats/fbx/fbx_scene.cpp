#include "fbx_scene.hpp"

#include <mtk/error.hpp>

#include <array>
#include <cmath>

namespace mtk::fbx {
namespace {

// "Hips\0\1Model" (binary) or "Model::Hips" (ASCII): the name part.
std::string object_name(std::string_view text) {
  if (const std::size_t sep = text.find(std::string_view("\0\1", 2)); sep != std::string_view::npos)
    return std::string(text.substr(0, sep));
  if (const std::size_t sep = text.find("::"); sep != std::string_view::npos) return std::string(text.substr(sep + 2));
  return std::string(text);
}

const std::vector<const Connection*> no_connections;

}  // namespace

PropertyTable::PropertyTable(const Document& document, const Node* own, const PropertyTable* fallback)
    : document_(&document), fallback_(fallback) {
  if (!own) return;
  // 7.x "P: name, type, label, flags, values..."; 6.x "Property: name, type, flags, values...".
  for (std::uint32_t i : document.children(*own)) {
    const Node& p = document.node(i);
    const std::size_t leading = p.name == "P" ? 4 : p.name == "Property" ? 3 : 0;
    if (leading == 0) continue;
    const std::span<const Property> all = document.properties(p);
    if (all.empty() || all[0].type != 'S') continue;
    own_[all[0].text] = all.size() > leading ? all.subspan(leading) : std::span<const Property>{};
  }
}

bool PropertyTable::has(std::string_view name) const { return own_.count(name) != 0 || (fallback_ && fallback_->has(name)); }

std::span<const Property> PropertyTable::values(std::string_view name) const {
  if (auto it = own_.find(name); it != own_.end()) return it->second;
  return fallback_ ? fallback_->values(name) : std::span<const Property>{};
}

double PropertyTable::number(std::string_view name, double otherwise) const {
  const std::span<const Property> v = values(name);
  return !v.empty() && v[0].is_number() && std::isfinite(v[0].number) ? v[0].number : otherwise;
}

Vec3 PropertyTable::vec3(std::string_view name, const Vec3& otherwise) const {
  const std::span<const Property> v = values(name);
  if (v.size() < 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number()) return otherwise;
  return {v[0].number, v[1].number, v[2].number};
}

std::string PropertyTable::text(std::string_view name, std::string otherwise) const {
  const std::span<const Property> v = values(name);
  return !v.empty() && v[0].type == 'S' ? document_->text(v[0]) : otherwise;
}

Scene::Scene(const Document& document) : document_(document) {
  read_templates();
  read_objects();
  read_connections();
  read_settings();
}

const Object* Scene::find(std::int64_t id) const {
  auto it = by_id_.find(id);
  return it == by_id_.end() ? nullptr : &objects_[it->second];
}

const Object* Scene::find_named(const std::string& key) const {
  auto it = name_ids_.find(key);
  return it == name_ids_.end() ? nullptr : find(it->second);
}

std::vector<const Object*> Scene::of_class(std::string_view class_name) const {
  std::vector<const Object*> out;
  for (const Object& o : objects_)
    if (o.class_name == class_name) out.push_back(&o);
  return out;
}

const std::vector<const Connection*>& Scene::sources(std::int64_t parent) const {
  auto it = sources_.find(parent);
  return it == sources_.end() ? no_connections : it->second;
}

const std::vector<const Connection*>& Scene::targets(std::int64_t child) const {
  auto it = targets_.find(child);
  return it == targets_.end() ? no_connections : it->second;
}

std::int64_t Scene::id_of_name(const std::string& key) {
  auto [it, added] = name_ids_.emplace(key, 0);
  // 6.x names become ids counted down from -2, out of the way of the scene root (0).
  if (added) it->second = -2 - static_cast<std::int64_t>(name_ids_.size());
  return it->second;
}

void Scene::read_templates() {
  const Node* definitions = document_.child(nullptr, "Definitions");
  if (!definitions) return;
  for (std::uint32_t i : document_.children(*definitions)) {
    const Node& type = document_.node(i);
    if (type.name != "ObjectType" || type.property_count == 0) continue;
    const std::string class_name(document_.properties(type)[0].text);
    if (const Node* t = document_.child(&type, "PropertyTemplate"))
      if (const Node* p = document_.child(t, "Properties70")) templates_.emplace(class_name, PropertyTable(document_, p, nullptr));
  }
}

void Scene::read_objects() {
  const Node* objects = document_.child(nullptr, "Objects");
  if (!objects) return;
  objects_.reserve(objects->child_count);
  for (std::uint32_t i : document_.children(*objects)) {
    const Node& node = document_.node(i);
    const std::span<const Property> p = document_.properties(node);
    Object o;
    o.class_name = std::string(node.name);
    o.node = &node;
    std::size_t next = 0;
    if (!p.empty() && (p[0].type == 'L' || p[0].type == 'I')) {  // 7.x: id, "name", "subclass"
      o.id = p[0].integer;
      next = 1;
    } else if (!p.empty() && p[0].type == 'S') {  // 6.x: "Class::Name", "subclass"
      o.id = id_of_name(document_.text(p[0]));
    } else {
      continue;
    }
    if (p.size() > next && p[next].type == 'S') o.name = object_name(document_.text(p[next]));
    if (p.size() > next + 1 && p[next + 1].type == 'S') o.subclass = document_.text(p[next + 1]);
    const Node* own = document_.child(&node, "Properties70");
    if (!own) own = document_.child(&node, "Properties60");
    auto t = templates_.find(o.class_name);
    o.properties = PropertyTable(document_, own, t == templates_.end() ? nullptr : &t->second);
    if (by_id_.count(o.id)) continue;  // a repeated id: the first object keeps it
    by_id_[o.id] = objects_.size();
    objects_.push_back(std::move(o));
  }
}

void Scene::read_connections() {
  const Node* connections = document_.child(nullptr, "Connections");
  if (!connections) return;
  connections_.reserve(connections->child_count);
  for (std::uint32_t i : document_.children(*connections)) {
    const Node& node = document_.node(i);
    if (node.name != "C" && node.name != "Connect") continue;
    const std::span<const Property> p = document_.properties(node);
    if (p.size() < 3 || p[0].type != 'S') continue;
    Connection c;
    const auto id = [&](const Property& v) -> std::optional<std::int64_t> {
      if (v.type == 'L' || v.type == 'I') return v.integer;
      if (v.type == 'S') {
        const std::string key = document_.text(v);
        if (key == "Model::Scene") return 0;  // 6.x's scene root
        return id_of_name(key);
      }
      return std::nullopt;
    };
    const auto child = id(p[1]), parent = id(p[2]);
    if (!child || !parent) continue;
    c.child = *child;
    c.parent = *parent;
    if (p[0].text == "OP" && p.size() > 3 && p[3].type == 'S') c.property = document_.text(p[3]);
    connections_.push_back(std::move(c));
  }
  for (const Connection& c : connections_) {
    sources_[c.parent].push_back(&c);
    targets_[c.child].push_back(&c);
  }
}

void Scene::read_settings() {
  const Node* global = document_.child(nullptr, "GlobalSettings");
  if (!global) return;
  const Node* own = document_.child(global, "Properties70");
  if (!own) own = document_.child(global, "Properties60");
  const PropertyTable table(document_, own, nullptr);
  const auto axis = [&](std::string_view name, int otherwise) {
    const double v = table.number(name, otherwise);
    return v == 0 || v == 1 || v == 2 ? static_cast<int>(v) : otherwise;
  };
  const auto sign = [&](std::string_view name) { return table.number(name, 1) < 0 ? -1 : 1; };
  settings_.up_axis = axis("UpAxis", 1);
  settings_.up_sign = sign("UpAxisSign");
  settings_.front_axis = axis("FrontAxis", 2);
  settings_.front_sign = sign("FrontAxisSign");
  settings_.coord_axis = axis("CoordAxis", 0);
  settings_.coord_sign = sign("CoordAxisSign");
  const double unit = table.number("UnitScaleFactor", 1);
  settings_.unit_scale_factor = unit > 0 && std::isfinite(unit) ? unit : 1;
  // TimeMode: the FBX SDK's EMode enum, in its order.
  static constexpr std::array<double, 19> rates = {
      0, 120, 100, 60, 50, 48, 30, 30, 30000.0 / 1001, 30000.0 / 1001, 25, 24, 1000, 24000.0 / 1001, 0, 96, 72, 60000.0 / 1001, 119.88};
  const double mode = table.number("TimeMode", 0);
  if (mode >= 1 && mode < static_cast<double>(rates.size()) && mode == std::floor(mode))
    settings_.frame_rate = rates[static_cast<std::size_t>(mode)];
  if (mode == 14 || settings_.frame_rate == 0) {
    const double custom = table.number("CustomFrameRate", 0);
    if (custom > 0 && std::isfinite(custom)) settings_.frame_rate = custom;
  }
  if (table.has("TimeSpanStart") && table.has("TimeSpanStop")) {
    const std::span<const Property> a = table.values("TimeSpanStart"), b = table.values("TimeSpanStop");
    if (!a.empty() && !b.empty()) {
      settings_.time_span_start = a[0].integer;
      settings_.time_span_stop = b[0].integer;
      settings_.has_time_span = true;
    }
  }
}

}  // namespace mtk::fbx
