#include <mtk/render/body_mesh.hpp>

#include <algorithm>
#include <array>

namespace mtk {
namespace {

void add_box(BodyMesh& mesh, const Vec3& from, const Vec3& to, double half_width, int joint) {
  Vec3 axis = to - from;
  const Vec3 d = axis.normalized();
  // Any unit vector not parallel to the bone gives the two side directions.
  const Vec3 helper = std::abs(d.y()) < 0.9 ? Vec3::UnitY() : Vec3::UnitX();
  const Vec3 u = d.cross(helper).normalized() * half_width;
  const Vec3 v = d.cross(u).normalized() * half_width;
  // Each face: outward normal, then four corners counter-clockwise seen from outside.
  auto face = [&](const Vec3& normal, const std::array<Vec3, 4>& corners) {
    const auto base = static_cast<std::uint32_t>(mesh.vertex_count());
    for (const Vec3& c : corners) {
      for (int k = 0; k < 3; ++k) {
        mesh.positions.push_back(static_cast<float>(c[k]));
        mesh.normals.push_back(static_cast<float>(normal[k]));
      }
      mesh.joints.push_back(static_cast<std::uint16_t>(joint));
    }
    for (std::uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) mesh.indices.push_back(base + i);
  };
  const Vec3 a = from, b = to;
  const Vec3 nu = u.normalized(), nv = v.normalized();
  // (u, v, d) is right-handed: v = d x u.
  face(nu, {a + u - v, a + u + v, b + u + v, b + u - v});
  face(-nu, {a - u + v, a - u - v, b - u - v, b - u + v});
  face(nv, {a + u + v, a - u + v, b - u + v, b + u + v});
  face(-nv, {a - u - v, a + u - v, b + u - v, b - u - v});
  face(-d, {a - u - v, a - u + v, a + u + v, a + u - v});
  face(d, {b - u - v, b + u - v, b + u + v, b - u + v});
}

}  // namespace

BodyMesh body_mesh(const Skeleton& skeleton, const std::vector<Vec3>& rest, double scale) {
  BodyMesh mesh;
  const double min_length = 1e-4 * scale;
  for (int j = 0; j < skeleton.size(); ++j) {
    std::vector<Vec3> tips;
    for (int c : skeleton.children(j)) tips.push_back(rest[static_cast<std::size_t>(c)]);
    if (skeleton[j].end_site) tips.push_back(rest[static_cast<std::size_t>(j)] + *skeleton[j].end_site);
    bool drew = false;
    for (const Vec3& tip : tips) {
      const Vec3& from = rest[static_cast<std::size_t>(j)];
      const double length = (tip - from).norm();
      if (length < min_length) continue;
      add_box(mesh, from, tip, std::clamp(0.1 * length, 0.005 * scale, 0.03 * scale), j);
      drew = true;
    }
    // A joint with no bone (a tip without end site, a root on top of its child) still
    // gets a small cube, so every joint is visible and every joint is used by the skin.
    if (!drew) {
      const Vec3 p = rest[static_cast<std::size_t>(j)];
      const double h = 0.015 * scale;
      add_box(mesh, p - Vec3(0, h, 0), p + Vec3(0, h, 0), h, j);
    }
  }
  return mesh;
}

}  // namespace mtk
