// SPDX-License-Identifier: Apache-2.0
#include "booth/core/masks.hpp"

#include <algorithm>
#include <cstdint>
#include <string>

namespace booth::core {
namespace {

// Containment is evaluated in double: centres and radii come from the file as doubles, and a
// float evaluation would move the boundary by rounding the file's values, not just the mesh's.
bool inside(const config::MaskRegion& r, const Vec3f& p) {
  const Vec3d d = p.cast<double>() - Vec3d(r.center[0], r.center[1], r.center[2]);
  if (r.shape == config::RegionShape::kSphere) return d.squaredNorm() <= r.radius * r.radius;
  double s = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double t = d[i] / r.radii[static_cast<std::size_t>(i)];
    s += t * t;
  }
  return s <= 1.0;
}

}  // namespace

std::vector<float> vertex_preserve_weights(const TriMesh& mesh, const config::MaskFile& mask) {
  if (mask.frame == config::MaskFrame::kHead) {
    throw config::ConfigError(
        "mask: the regions are in head coordinates (frame = \"head\", a preset): place them on "
        "the mesh first (booth masks HEAD OUT.toml --preset FILE)");
  }
  std::vector<float> weights(mesh.vertex_count(), kNotPreserved);
  for (const config::MaskRegion& r : mask.regions) {
    const auto a = static_cast<float>(r.a);
    if (r.shape == config::RegionShape::kVertices) {
      for (std::uint32_t v : r.vertices) {
        if (v >= mesh.vertex_count()) {
          throw config::ConfigError("region '" + r.name + "': vertex " + std::to_string(v) +
                                    " is out of range: the mesh has " +
                                    std::to_string(mesh.vertex_count()) + " vertices");
        }
        weights[v] = std::max(weights[v], a);
      }
      continue;
    }
    for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
      if (inside(r, mesh.positions[v])) weights[v] = std::max(weights[v], a);
    }
  }
  return weights;
}

}  // namespace booth::core
