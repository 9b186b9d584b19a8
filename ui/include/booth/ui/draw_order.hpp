// SPDX-License-Identifier: Apache-2.0
#pragma once
// What the renderer does to a mesh it uploads for draw_scene (renderer.hpp) so that every instance
// costs less: its faces in an order for the GPU's post-transform vertex cache, and which faces it
// can skip (back-face culling) because no viewpoint outside a closed mesh sees them.

#include <cstddef>
#include <span>
#include <vector>

#include "booth/core/mesh.hpp"

namespace booth::ui {

// The same faces (each with its corners in the same cyclic order, so the winding stays) in an
// order that reuses recently transformed vertices: Tipsify (Sander, Nehab and Barczak, "Fast
// triangle reordering for vertex locality and reduced overdraw", SIGGRAPH 2007) for a FIFO cache
// of `cache_size` vertices (>= 3). Faces must reference vertices below `vertices`. O(F + V).
[[nodiscard]] std::vector<core::Face> cache_ordered_faces(std::span<const core::Face> faces,
                                                          std::size_t vertices,
                                                          std::size_t cache_size = 16);

// The average cache miss ratio of `faces` on a FIFO cache of `cache_size` vertices: vertex
// transforms per face, 3 for no reuse, about 0.5-0.7 for a well-ordered closed mesh.
[[nodiscard]] double fifo_acmr(std::span<const core::Face> faces, std::size_t vertices,
                               std::size_t cache_size = 16);

// The faces of `mesh` that cannot be seen from outside it: kBack for a closed, 2-manifold,
// consistently oriented mesh wound counter-clockwise seen from outside (positive signed volume),
// kFront for one wound the other way, kNone for anything else (a mesh with a boundary, such as a
// scan with holes, shows its inside through them). O(F log F).
enum class HiddenFaces { kNone, kBack, kFront };
[[nodiscard]] HiddenFaces hidden_faces(const core::TriMesh& mesh);

}  // namespace booth::ui
