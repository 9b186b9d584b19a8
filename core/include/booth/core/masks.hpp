// SPDX-License-Identifier: Apache-2.0
#pragma once
// Preserved feature regions on a mesh: from region shapes (config::MaskFile) to a per-vertex
// weight that the simplifier reads (the paper's Algorithm 1 constant `a`).

#include <vector>

#include "booth/config/mask_file.hpp"
#include "booth/core/mesh.hpp"

namespace booth::core {

// Per-vertex Algorithm 1 constant: a >= 0 inside a preserved region, kNotPreserved (< 0) outside.
// Where regions overlap, the largest a wins.
inline constexpr float kNotPreserved = -1.0f;

// Evaluates every region on the mesh's vertices. A "vertices" region with an index beyond the mesh
// throws config::ConfigError naming the region and the index, and so does a mask in head
// coordinates (a preset: place it with map_mask_preset first). O(V * regions).
[[nodiscard]] std::vector<float> vertex_preserve_weights(const TriMesh& mesh,
                                                         const config::MaskFile& mask);

}  // namespace booth::core
