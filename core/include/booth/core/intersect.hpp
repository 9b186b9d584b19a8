// SPDX-License-Identifier: Apache-2.0
#pragma once
// Self-intersections of a part of a mesh: the product's own check of the fused seam (the tests
// also check whole meshes with CGAL, which the arm64 build may lack).
//
// Two faces intersect when they share a point other than their common vertices and edge: also
// when a vertex of one is at the very place of a different vertex of the other (the fans of a
// pinch that repair() split into copies touch there; CGAL counts those too). Otherwise tested
// exactly as far as double-precision orientation predicates go, on the float positions:
//   - faces with no common vertex: an edge of one crosses the other (strictly: the edge's ends
//     on opposite sides of its plane, the crossing strictly inside it) or the other way round;
//     two non-coplanar triangles that meet always do this (the segment they share ends on an
//     edge of one of them). Coplanar overlaps and other touching are not counted.
//   - faces with one common vertex: the edge of one opposite that vertex crosses the other, or
//     the other way round.
//   - faces with a common edge: only when they fold onto each other (the two far vertices on the
//     same side, the faces within 1e-6 rad of coplanar).
// Candidates come from a uniform grid over the faces asked about (cells about twice their mean
// edge), holding every face of the mesh whose bounding box reaches it.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "booth/core/mesh.hpp"

namespace booth::core {

struct IntersectionReport {
  std::size_t pairs = 0;          // intersecting face pairs with at least one face asked about
  std::size_t faces_checked = 0;  // faces asked about
  std::size_t neighbours = 0;     // other faces within their bounding box
  std::size_t tests = 0;          // face pairs tested exactly
  double ms = 0.0;
  // The intersecting pairs (face indices, the smaller first), in the order found: what a repair
  // (untangle.hpp) takes away around.
  std::vector<std::array<std::uint32_t, 2>> found;
};

// Intersecting pairs among `faces` (indices into mesh.faces) and between them and the rest of
// the mesh; each pair once. Face indices must be valid (std::out_of_range otherwise); faces that
// repeat a vertex are skipped. O(F + tests), tests about faces x (faces per cell).
[[nodiscard]] IntersectionReport self_intersections(const TriMesh& mesh,
                                                    std::span<const std::uint32_t> faces);

}  // namespace booth::core
