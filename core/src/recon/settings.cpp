// SPDX-License-Identifier: Apache-2.0
// The reconstruction's settings checked and sized (settings.hpp).

#include "settings.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "colour_volume.hpp"
#include "volume.hpp"

namespace booth::core::recon_parts {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("recon settings: " + what);
}

}  // namespace

void validate(const ReconSettings& s) {
  require(s.min_depth_m > 0 && s.max_depth_m > s.min_depth_m,
          "min_depth_m = " + std::to_string(s.min_depth_m) +
              ", max_depth_m = " + std::to_string(s.max_depth_m) + ": need 0 < min < max");
  require(s.bilateral_radius_px >= 0 && s.bilateral_radius_px <= 8,
          "bilateral_radius_px = " + std::to_string(s.bilateral_radius_px) + ": must be in [0, 8]");
  require(s.bilateral_sigma_px > 0 && s.bilateral_sigma_depth_m > 0,
          "bilateral sigmas must be > 0");
  require(s.crop_radius_m > 0 && s.crop_half_height_m > 0, "crop sizes must be > 0");
  require(s.volume_resolution >= 8 && s.volume_resolution <= 2048,
          "volume_resolution = " + std::to_string(s.volume_resolution) + ": must be in [8, 2048]");
  require(s.voxel_size_m > 0, "voxel_size_m = " + std::to_string(s.voxel_size_m) + ": must be > 0");
  require(s.truncation_m >= s.voxel_size_m,
          "truncation_m = " + std::to_string(s.truncation_m) + ": must be at least voxel_size_m");
  require(s.max_weight >= 1 && s.max_weight <= 65535, "max_weight must be in [1, 65535]");
  require(s.pyramid_levels >= 1 && s.pyramid_levels <= 4,
          "pyramid_levels = " + std::to_string(s.pyramid_levels) + ": must be in [1, 4]");
  require(s.tracking_max_width >= 40, "tracking_max_width must be at least 40");
  require(s.icp_max_distance_m > 0 && s.icp_max_normal_deg > 0 && s.icp_max_normal_deg < 90,
          "ICP thresholds out of range");
  require(s.axis_direction.norm() > 0, "axis_direction must not be zero");
  require(s.prior_sigma_data_m > 0 && s.prior_sigma_rot_deg > 0 && s.prior_sigma_trans_m > 0,
          "prior sigmas must be > 0");
  require(s.keyframe_track_deg >= 0 && s.keyframe_track_deg < 360,
          "keyframe_track_deg = " + std::to_string(s.keyframe_track_deg) + ": must be in [0, 360)");
  require(s.threads >= 1 && s.threads <= 64,
          "threads = " + std::to_string(s.threads) + ": must be in [1, 64]");
  require(s.colour_max_bricks >= 0,
          "colour_max_bricks = " + std::to_string(s.colour_max_bricks) + ": must be >= 0");
  require(
      s.colour_max_angle_deg > 0 && s.colour_max_angle_deg < 90,
      "colour_max_angle_deg = " + std::to_string(s.colour_max_angle_deg) + ": must be in (0, 90)");
  require(s.colour_blur_ratio >= 0 && s.colour_blur_ratio < 1,
          "colour_blur_ratio = " + std::to_string(s.colour_blur_ratio) + ": must be in [0, 1)");
}

int bricks_per_side(const ReconSettings& s) {
  return (s.volume_resolution + kBrick - 1) / kBrick;
}

int colour_bricks(const ReconSettings& s) {
  const int nb = bricks_per_side(s);
  return s.colour_max_bricks > 0 ? s.colour_max_bricks : std::max(1, nb * nb * nb / 4);
}

std::size_t colour_bytes(const ReconSettings& s) {
  return s.fuse_colour ? recon_parts::ColourVolume::bytes(bricks_per_side(s), colour_bricks(s)) : 0;
}

std::size_t volume_bytes(const ReconSettings& s) {
  const auto n = static_cast<std::size_t>(s.volume_resolution);
  return n * n * n * (sizeof(std::int16_t) + sizeof(std::uint16_t));
}

int tracking_factor(const ReconSettings& s, int width) {
  int f = 1;
  while (width / f > s.tracking_max_width) f *= 2;
  return f;
}

}  // namespace booth::core::recon_parts
