#pragma once
// A plain body for a skeleton, so a viewer shows the motion without a character: one box
// per bone (joint to child, or to its end site), rigidly bound to the bone's joint.

#include <mtk/skeleton.hpp>

#include <cstdint>
#include <vector>

namespace mtk {

struct BodyMesh {
  std::vector<float> positions;        // xyz per vertex, bind pose (rest, world space)
  std::vector<float> normals;          // xyz per vertex, unit length
  std::vector<std::uint16_t> joints;   // the joint each vertex follows
  std::vector<std::uint32_t> indices;  // triangles, counter-clockwise seen from outside
  int vertex_count() const { return static_cast<int>(joints.size()); }
};

// `rest` holds each joint's rest position (world space, all rotations identity); `scale` is
// the skeleton's height, which sets box thickness and the size of a bone-less joint's cube.
BodyMesh body_mesh(const Skeleton& skeleton, const std::vector<Vec3>& rest, double scale);

}  // namespace mtk
