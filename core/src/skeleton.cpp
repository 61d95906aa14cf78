#include <mtk/error.hpp>
#include <mtk/skeleton.hpp>

#include <algorithm>
#include <cmath>
#include <unordered_set>

namespace mtk {

const char* to_string(Channel channel) {
  switch (channel) {
    case Channel::tx:
      return "tx";
    case Channel::ty:
      return "ty";
    case Channel::tz:
      return "tz";
    case Channel::rx:
      return "rx";
    case Channel::ry:
      return "ry";
    case Channel::rz:
      return "rz";
    case Channel::length:
      return "l";
  }
  return "?";
}

bool is_rotation(Channel c) { return c == Channel::rx || c == Channel::ry || c == Channel::rz; }
bool is_translation(Channel c) { return c == Channel::tx || c == Channel::ty || c == Channel::tz; }

Axis channel_axis(Channel c) {
  switch (c) {
    case Channel::tx:
    case Channel::rx:
      return Axis::x;
    case Channel::ty:
    case Channel::ry:
      return Axis::y;
    default:
      return Axis::z;
  }
}

int Skeleton::find(std::string_view name) const {
  for (int j = 0; j < size(); ++j)
    if (joints[static_cast<std::size_t>(j)].name == name) return j;
  return -1;
}

std::vector<int> Skeleton::children(int joint) const {
  std::vector<int> out;
  for (int j = joint + 1; j < size(); ++j)
    if ((*this)[j].parent == joint) out.push_back(j);
  return out;
}

int Skeleton::depth(int joint) const {
  int d = 0;
  for (int p = (*this)[joint].parent; p >= 0; p = (*this)[p].parent) ++d;
  return d;
}

std::vector<Axis> Skeleton::rotation_axes(int joint) const {
  const Joint& jt = (*this)[joint];
  std::vector<Axis> axes;
  for (Channel c : jt.channels)
    if (is_rotation(c)) axes.push_back(channel_axis(c));
  if (jt.composition == RotationComposition::first_innermost) std::reverse(axes.begin(), axes.end());
  return axes;
}

int Skeleton::channel_count() const {
  int n = 0;
  for (const Joint& j : joints) n += static_cast<int>(j.channels.size());
  return n;
}

std::vector<std::string> Skeleton::problems() const {
  std::vector<std::string> out;
  if (joints.empty()) out.push_back("skeleton has no joints");
  std::unordered_set<std::string_view> names;
  std::vector<int> depth(joints.size(), 0);
  for (int j = 0; j < size(); ++j) {
    const Joint& jt = (*this)[j];
    if (jt.parent >= 0 && jt.parent < j) {
      depth[static_cast<std::size_t>(j)] = depth[static_cast<std::size_t>(jt.parent)] + 1;
      if (depth[static_cast<std::size_t>(j)] == max_skeleton_depth + 1)
        out.push_back("joint " + std::to_string(j) + ": joints nest deeper than " + std::to_string(max_skeleton_depth) +
                      " levels (no real skeleton does; file formats and their readers cannot hold it)");
    }
    std::string who = "joint " + std::to_string(j) + " '" + jt.name + "'";
    if (jt.name.empty()) out.push_back("joint " + std::to_string(j) + " has no name");
    if (!names.insert(jt.name).second) out.push_back(who + ": duplicate joint name");
    if (jt.parent >= j || jt.parent < -1) out.push_back(who + ": parent index must come before the joint");
    if (!jt.offset.allFinite())
      out.push_back(who + ": offset is not finite");
    else if (jt.offset.cwiseAbs().maxCoeff() > max_length_value)
      out.push_back(who + ": offset is beyond " + max_length_text());
    if (jt.end_site && !jt.end_site->allFinite())
      out.push_back(who + ": end site is not finite");
    else if (jt.end_site && jt.end_site->cwiseAbs().maxCoeff() > max_length_value)
      out.push_back(who + ": end site is beyond " + max_length_text());
    if (std::abs(jt.channel_frame.norm() - 1.0) > 1e-9) out.push_back(who + ": channel frame is not a unit quaternion");
    bool seen[7] = {};
    for (Channel c : jt.channels) {
      if (seen[static_cast<int>(c)]) out.push_back(who + ": channel " + to_string(c) + " listed twice");
      seen[static_cast<int>(c)] = true;
    }
  }
  return out;
}

std::string replace_control_characters(std::string name, char with) {
  for (char& c : name)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = with;
  return name;
}

std::vector<std::string> writable_names(const Skeleton& skeleton, const std::function<std::string(const std::string&)>& clean,
                                        std::vector<std::string>* changed) {
  std::vector<std::string> out;
  out.reserve(skeleton.joints.size());
  std::unordered_set<std::string> taken;
  // Names already fine keep their spelling even if a changed one would take it first.
  std::vector<bool> kept(skeleton.joints.size());
  for (std::size_t j = 0; j < skeleton.joints.size(); ++j) {
    const std::string& name = skeleton.joints[j].name;
    kept[j] = !name.empty() && clean(name) == name && taken.insert(name).second;
  }
  for (std::size_t j = 0; j < skeleton.joints.size(); ++j) {
    const std::string& name = skeleton.joints[j].name;
    if (kept[j]) {
      out.push_back(name);
      continue;
    }
    std::string base = clean(name);
    if (base.empty()) base = "joint" + std::to_string(j);
    std::string unique = base;
    for (int k = 2; !taken.insert(unique).second; ++k) unique = base + "_" + std::to_string(k);
    if (changed) changed->push_back("'" + printable(name) + "' as '" + printable(unique) + "'");
    out.push_back(std::move(unique));
  }
  return out;
}

Skeleton with_writable_names(const Skeleton& skeleton, const std::function<std::string(const std::string&)>& clean,
                             const std::string& format, Diagnostics& diagnostics) {
  std::vector<std::string> changed;
  std::vector<std::string> names = writable_names(skeleton, clean, &changed);
  warn_renamed(changed, format, diagnostics);
  Skeleton out = skeleton;
  for (std::size_t j = 0; j < names.size(); ++j) out.joints[j].name = std::move(names[j]);
  return out;
}

std::string unique_tip_name(const std::string& joint_name, std::vector<std::string>& taken) {
  std::string name = joint_name + "_end";
  for (int k = 2; std::find(taken.begin(), taken.end(), name) != taken.end(); ++k) name = joint_name + "_end" + std::to_string(k);
  taken.push_back(name);
  return name;
}

void warn_renamed(const std::vector<std::string>& changed, const std::string& format, Diagnostics& diagnostics) {
  if (changed.empty()) return;
  std::string list;
  for (std::size_t k = 0; k < changed.size() && k < 4; ++k) list += (k ? ", " : "") + changed[k];
  if (changed.size() > 4) list += " and " + std::to_string(changed.size() - 4) + " more";
  diagnostics.warning(std::to_string(changed.size()) + " joint names written differently, as " + format + " can hold them: " + list);
}

Quat channel_rotation(const Joint& joint, std::span<const double> rotation_radians) {
  double sines[3], cosines[3];
  const std::size_t n = std::min<std::size_t>(rotation_radians.size(), 3);
  for (std::size_t k = 0; k < n; ++k) ::sincos(0.5 * rotation_radians[k], &sines[k], &cosines[k]);
  return channel_rotation(joint, std::span<const double>(sines, n), std::span<const double>(cosines, n));
}

ChannelRotationPlan channel_rotation_plan(const Joint& joint, std::size_t slots) {
  ChannelRotationPlan plan;
  std::size_t n = 0;
  for (Channel c : joint.channels) {
    if (!is_rotation(c) || n == 3 || n == slots) continue;
    plan.axes[n] = channel_axis(c);
    plan.slots[n] = static_cast<std::uint8_t>(n);
    ++n;
  }
  if (joint.composition == RotationComposition::first_innermost) {
    std::reverse(plan.axes, plan.axes + n);
    std::reverse(plan.slots, plan.slots + n);
  }
  plan.count = static_cast<std::uint8_t>(n);
  plan.framed = joint.channel_frame.coeffs() != Quat::Identity().coeffs();
  plan.frame = joint.channel_frame;
  return plan;
}

Quat channel_rotation(const Joint& joint, std::span<const double> half_sines, std::span<const double> half_cosines) {
  return channel_rotation(channel_rotation_plan(joint, half_sines.size()), half_sines.data(), half_cosines.data());
}

double channel_values(const Joint& joint, const Quat& local, std::span<double> rotation_radians, std::span<const double> near) {
  Axis axes[3];
  std::size_t n = 0;
  for (Channel c : joint.channels)
    if (is_rotation(c) && n < 3) axes[n++] = channel_axis(c);
  if (n == 0) return rotation_distance(local, Quat::Identity());
  const bool innermost = joint.composition == RotationComposition::first_innermost;
  if (innermost) std::reverse(axes, axes + n);
  Quat m = joint.channel_frame.conjugate() * local * joint.channel_frame;
  double reversed_near[3];
  std::span<const double> near_outer = near;
  if (innermost && near.size() == n) {
    std::reverse_copy(near.begin(), near.end(), reversed_near);
    near_outer = std::span<const double>(reversed_near, n);
  }
  double residual = decompose_rotation(m, std::span<const Axis>(axes, n), rotation_radians.first(n), near_outer);
  if (innermost) std::reverse(rotation_radians.begin(), rotation_radians.begin() + static_cast<std::ptrdiff_t>(n));
  return residual;
}

}  // namespace mtk
