// SPDX-License-Identifier: Apache-2.0
#pragma once
// The plain mesh value handed between the booth's stages.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <vector>

namespace booth::core {

using Vec2f = Eigen::Vector2f;
using Vec3f = Eigen::Vector3f;
using Vec3d = Eigen::Vector3d;
using Face = std::array<std::uint32_t, 3>;

// An indexed triangle mesh: positions in metres unless a stage says otherwise, faces as three
// vertex indices in counter-clockwise order seen from outside. A TriMesh is a plain value: it
// owns no device, no cache and no hidden state, so it can be copied, moved and compared.
struct TriMesh {
  std::vector<Vec3f> positions;
  std::vector<Face> faces;

  [[nodiscard]] std::size_t vertex_count() const { return positions.size(); }
  [[nodiscard]] std::size_t face_count() const { return faces.size(); }
  [[nodiscard]] bool empty() const { return faces.empty(); }
};

struct Aabb {
  Vec3f min{Vec3f::Constant(0.0f)};
  Vec3f max{Vec3f::Constant(0.0f)};
  [[nodiscard]] float diagonal() const { return (max - min).norm(); }
};

// Bounding box of the positions that faces reference; zero box for an empty mesh. O(F).
[[nodiscard]] Aabb bounding_box(const TriMesh& mesh);

// Unnormalised normal (twice the area, along the normal) of face f. Precondition: f < face_count.
[[nodiscard]] Vec3d face_cross(const TriMesh& mesh, std::size_t f);

// Sum of the face areas, in squared mesh units. O(F).
[[nodiscard]] double surface_area(const TriMesh& mesh);

// Mean edge length over the faces' edges (each interior edge counted twice), in mesh units; 0 for
// an empty mesh. O(F).
[[nodiscard]] double mean_edge_length(const TriMesh& mesh);

// Drops vertices that no face references and renumbers the faces. Returns, for each old vertex,
// its new index or UINT32_MAX when it was dropped. O(V + F).
std::vector<std::uint32_t> remove_unreferenced_vertices(TriMesh& mesh);

// Scales every position by s about the origin. O(V).
void scale(TriMesh& mesh, float s);

}  // namespace booth::core
