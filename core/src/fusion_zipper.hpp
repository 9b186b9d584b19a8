#pragma once
// The fallback of fuse() (fusion.hpp) when no band of the head or the body maps onto the strip.
#include <cstdint>
#include <span>

#include "booth/core/fusion.hpp"

namespace booth::core {

// Inputs as fuse() checks them (clean, one piece, one loop each, facing each other). Cuts a band
// of 5 mm from each side by a plane (or none where the cut is refused) and joins the rims with up
// to 4 rows of vertices placed by eq. 6; report.fallback says so. Throws FusionError when the
// result is not closed, clean and in one piece.
[[nodiscard]] FusionResult fuse_zipper(const TriMesh& head, const BoundaryLoop& head_loop,
                                       const TriMesh& body, const BoundaryLoop& body_loop,
                                       std::span<const std::uint8_t> head_flags);

}  // namespace booth::core
