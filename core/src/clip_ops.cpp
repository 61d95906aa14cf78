#include <mtk/clip_ops.hpp>

#include <algorithm>
#include <string>
#include <string_view>
#include <unordered_map>

namespace mtk {

namespace {

Quat conjugated(const Mat3& m, const Quat& q) {
  // M R M^T is a proper rotation even for a reflection M (det -1 twice).
  Mat3 r = m * q.toRotationMatrix() * m.transpose();
  Quat out(r);
  return out.normalized();
}

}  // namespace

void change_basis(Clip& clip, const Mat3& m) {
  const bool proper = m.determinant() > 0;
  for (Joint& j : clip.skeleton.joints) {
    j.offset = m * j.offset;
    if (j.end_site) *j.end_site = m * *j.end_site;
    // An Acclaim axis frame C turns with the body (C' = M C), so the dof values that
    // C' M C'^T describes stay the same. A reflection cannot be folded into C (it would
    // be improper): the frame is conjugated and the values change sign as mirroring must.
    // BVH joints keep the identity frame; exporters decompose the new rotations.
    const bool identity = j.channel_frame.coeffs() == Quat::Identity().coeffs();
    if (!proper)
      j.channel_frame = conjugated(m, j.channel_frame);
    else if (!identity)
      j.channel_frame = Quat(Mat3(m * j.channel_frame.toRotationMatrix())).normalized();
  }
  if (m == Mat3::Identity()) return;
  if (proper) {
    // A rotation conjugates as a quaternion: the same result, without matrices.
    const Quat r = Quat(m).normalized();
    const Quat r_inverse = r.conjugate();
    for (Quat& q : clip.motion.rotations()) q = (r * q * r_inverse).normalized();
  } else {
    for (Quat& q : clip.motion.rotations()) q = conjugated(m, q);
  }
  for (Vec3& t : clip.motion.translations()) t = m * t;
  for (Vec3& p : clip.markers.positions) p = m * p;  // a gap (NaN) stays one
}

void scale_lengths(Clip& clip, double factor) {
  if (factor == 1.0) return;
  for (Joint& j : clip.skeleton.joints) {
    j.offset *= factor;
    if (j.end_site) *j.end_site *= factor;
  }
  for (Vec3& t : clip.motion.translations()) t *= factor;
  for (Vec3& p : clip.markers.positions) p *= factor;
}

MirrorPairs mirror_pairs(const Skeleton& skeleton) {
  std::vector<std::string> names;
  names.reserve(skeleton.joints.size());
  for (const Joint& j : skeleton.joints) names.push_back(j.name);
  return mirror_pairs(names);
}

MirrorPairs mirror_pairs(const std::vector<std::string>& names) {
  const std::size_t n = names.size();
  std::unordered_map<std::string_view, int> index;
  for (std::size_t j = 0; j < n; ++j) index.emplace(names[j], static_cast<int>(j));
  auto find = [&](const std::string& name) {
    const auto found = index.find(name);
    return found == index.end() ? -1 : found->second;
  };
  MirrorPairs out{std::vector<int>(n), std::vector<int>(n, 0)};
  for (std::size_t j = 0; j < n; ++j) out.partner[j] = static_cast<int>(j);
  struct Candidate {
    std::string name;
    int side;  // side of the original name when this rule applies
  };
  // Candidate counterpart names of a name without its namespace, most specific first.
  auto candidates = [](const std::string& name) {
    std::vector<Candidate> out;
    auto swap_word = [&](const std::string& a, const std::string& b, int side) {
      for (std::size_t at = name.find(a); at != std::string::npos; at = name.find(a, at + 1))
        out.push_back({name.substr(0, at) + b + name.substr(at + a.size()), side});
    };
    swap_word("Left", "Right", +1);
    swap_word("Right", "Left", -1);
    swap_word("left", "right", +1);
    swap_word("right", "left", -1);
    auto swap_suffix = [&](const std::string& a, const std::string& b, int side) {
      if (name.size() > a.size() && name.compare(name.size() - a.size(), a.size(), a) == 0)
        out.push_back({name.substr(0, name.size() - a.size()) + b, side});
    };
    for (const char* l : {"_L", ".L", "_l"}) {
      std::string left(l), right(l);
      right.back() = left.back() == 'L' ? 'R' : 'r';
      swap_suffix(left, right, +1);
      swap_suffix(right, left, -1);
    }
    if (name.size() > 1) {
      const char first = name[0];
      const char other = first == 'l' ? 'r' : first == 'r' ? 'l' : first == 'L' ? 'R' : first == 'R' ? 'L' : 0;
      if (other) out.push_back({std::string(1, other) + name.substr(1), (first == 'l' || first == 'L') ? +1 : -1});
    }
    return out;
  };
  for (std::size_t j = 0; j < n; ++j) {
    const std::string& full = names[j];
    std::size_t colon = full.rfind(':');
    std::string prefix = colon == std::string::npos ? "" : full.substr(0, colon + 1);
    for (const Candidate& c : candidates(full.substr(prefix.size()))) {
      int k = find(prefix + c.name);
      if (k >= 0 && static_cast<std::size_t>(k) != j) {
        out.partner[j] = k;
        out.side[j] = c.side;
        break;
      }
    }
  }
  // Keep only symmetric pairs with opposite sides, so a lone or ambiguous name stays itself.
  for (std::size_t j = 0; j < n; ++j) {
    auto k = static_cast<std::size_t>(out.partner[j]);
    if (k != j && (out.partner[k] != static_cast<int>(j) || out.side[k] != -out.side[j])) {
      out.partner[j] = static_cast<int>(j);
      out.side[j] = 0;
    }
  }
  for (std::size_t j = 0; j < n; ++j)
    if (out.partner[j] == static_cast<int>(j)) out.side[j] = 0;
  return out;
}

Mat3 up_axis_conversion(UpAxis from, UpAxis to) {
  if (from == to) return Mat3::Identity();
  // Z-up to Y-up: rotate -90 degrees about X (z goes to y, y goes to -z).
  Mat3 z_to_y = Eigen::AngleAxisd(-std::numbers::pi / 2, Vec3::UnitX()).toRotationMatrix();
  return from == UpAxis::z ? z_to_y : Mat3(z_to_y.transpose());
}

}  // namespace mtk
