// SPDX-License-Identifier: Apache-2.0
#pragma once
// The TSDF volume of the reconstruction (recon.cpp) as marching cubes (marching_cubes.cpp) reads
// it: the voxels, their weights and the bricks ever integrated.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "booth/core/mesh.hpp"

namespace booth::core::recon_parts {

inline constexpr int kBrick = 8;  // a brick is kBrick^3 voxels

// A read-only view of Reconstructor::Impl's volume: n^3 voxels (x fastest) of side voxel_size_m
// from origin (the corner of voxel (0,0,0)), nb^3 bricks.
struct VolumeView {
  int n = 0;   // volume resolution
  int nb = 0;  // bricks per side
  Eigen::Vector3d origin;
  double voxel_size_m = 0.0;
  const std::vector<std::int16_t>& tsdf;
  const std::vector<std::uint16_t>& weight;
  const std::vector<std::uint8_t>& brick_seen;  // ever integrated

  [[nodiscard]] std::size_t index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * n + y) * n + x;
  }

  // Marching cubes in its tetrahedral form (see recon.hpp, extract_mesh): welded vertices on the
  // lattice edges, faces toward positive TSDF, only cells whose 8 corners all have weight > 0.
  [[nodiscard]] TriMesh extract() const;
};

}  // namespace booth::core::recon_parts
