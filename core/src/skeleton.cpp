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
  for (int j = 0; j < size(); ++j) {
    const Joint& jt = (*this)[j];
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
