// SPDX-License-Identifier: Apache-2.0
#pragma once
// The reconstruction's settings checked and sized (recon.cpp's; private to core/src/recon/): the
// checks of ReconSettings, and the bytes and sizes the settings give.
#include <cstddef>

#include "booth/core/recon.hpp"

namespace booth::core::recon_parts {

// Throws std::invalid_argument "recon settings: <field> = <value>: <reason>" for a setting out of
// its range (recon.hpp gives them).
void validate(const ReconSettings& s);
// Bricks of kBrick^3 voxels along a side of the volume.
[[nodiscard]] int bricks_per_side(const ReconSettings& s);
// The colour volume's coloured bricks: colour_max_bricks, or a quarter of the volume's.
[[nodiscard]] int colour_bricks(const ReconSettings& s);
// The colour volume's bytes; 0 without fuse_colour.
[[nodiscard]] std::size_t colour_bytes(const ReconSettings& s);
// The TSDF's bytes: 4 a voxel.
[[nodiscard]] std::size_t volume_bytes(const ReconSettings& s);
// The power of two the input is subsampled by for tracking (to tracking_max_width or less).
[[nodiscard]] int tracking_factor(const ReconSettings& s, int width);

}  // namespace booth::core::recon_parts
