// SPDX-License-Identifier: Apache-2.0
#pragma once
// The fallback of fuse() (fusion.hpp) when no band of the head or the body maps onto the strip.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "booth/core/fusion.hpp"

namespace booth::core {

// Inputs as fuse() checks them (clean, one piece, one loop each, facing each other). Cuts a band
// of 5 mm from each side by a plane (or none where the cut is refused) and joins the rims with up
// to 4 rows of vertices placed by eq. 6; report.fallback says so. Throws FusionError when the
// result is not closed, clean and in one piece.
// Ring distance of every vertex from the loop: breadth first over the faces' edges, both ways
// (max for a vertex it does not reach). Shared by both fusions (fusion.cpp).
[[nodiscard]] std::vector<std::size_t> ring_distance(const TriMesh& mesh, const BoundaryLoop& loop);

[[nodiscard]] FusionResult fuse_zipper(const TriMesh& head, const BoundaryLoop& head_loop,
                                       const TriMesh& body, const BoundaryLoop& body_loop,
                                       std::span<const std::uint8_t> head_flags);

}  // namespace booth::core
