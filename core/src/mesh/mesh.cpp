// SPDX-License-Identifier: Apache-2.0
#include "booth/core/mesh.hpp"

#include <limits>

namespace booth::core {

Aabb bounding_box(const TriMesh& mesh) {
  Aabb box;
  if (mesh.faces.empty()) return box;
  box.min = Vec3f::Constant(std::numeric_limits<float>::max());
  box.max = Vec3f::Constant(std::numeric_limits<float>::lowest());
  for (const Face& f : mesh.faces) {
    for (std::uint32_t v : f) {
      box.min = box.min.cwiseMin(mesh.positions[v]);
      box.max = box.max.cwiseMax(mesh.positions[v]);
    }
  }
  return box;
}

Vec3d face_cross(const TriMesh& mesh, std::size_t f) {
  const Face& t = mesh.faces[f];
  const Vec3d a = mesh.positions[t[0]].cast<double>();
  const Vec3d b = mesh.positions[t[1]].cast<double>();
  const Vec3d c = mesh.positions[t[2]].cast<double>();
  return (b - a).cross(c - a);
}

double surface_area(const TriMesh& mesh) {
  double area = 0.0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) area += 0.5 * face_cross(mesh, f).norm();
  return area;
}

double mean_edge_length(const TriMesh& mesh) {
  if (mesh.faces.empty()) return 0.0;
  double sum = 0.0;
  for (const Face& t : mesh.faces) {
    for (int i = 0; i < 3; ++i) {
      sum += (mesh.positions[t[i]] - mesh.positions[t[(i + 1) % 3]]).cast<double>().norm();
    }
  }
  return sum / (3.0 * static_cast<double>(mesh.faces.size()));
}

std::vector<std::uint32_t> remove_unreferenced_vertices(TriMesh& mesh) {
  // Order-preserving: kept vertices keep their relative order, so masks given as vertex indices
  // stay meaningful through a remap.
  constexpr std::uint32_t kDropped = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> remap(mesh.positions.size(), kDropped);
  for (const Face& t : mesh.faces) {
    for (std::uint32_t v : t) remap[v] = 0;
  }
  std::uint32_t next = 0;
  for (std::size_t v = 0; v < remap.size(); ++v) {
    if (remap[v] == kDropped) continue;
    remap[v] = next;
    mesh.positions[next++] = mesh.positions[v];
  }
  mesh.positions.resize(next);
  for (Face& t : mesh.faces) {
    for (std::uint32_t& v : t) v = remap[v];
  }
  return remap;
}

void scale(TriMesh& mesh, float s) {
  for (Vec3f& p : mesh.positions) p *= s;
}

}  // namespace booth::core
