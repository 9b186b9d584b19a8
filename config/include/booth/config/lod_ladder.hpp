// SPDX-License-Identifier: Apache-2.0
#pragma once
// A LOD ladder: the levels of detail of a LOD set, how fine each is, and the viewing distance at
// which a crowd engine switches to it (the paper's section 3 crowd experiment). The form
// (config/ladders/default.toml is the default and says where its numbers come from):
//
//   name = "crowd"                  # optional; written into each set's manifest
//   vertical_fov_deg = 60.0         # the crowd camera's vertical field of view, in (0, 180)
//   avatar_height_m = 1.75          # the avatar height the screen coverage is computed for, > 0
//   mask = "../masks/head.toml"     # optional preset mask, relative to this file's folder
//   switch_ssim = 0.97              # optional: each switch must look alike (in (0, 1])
//   switch_view_height_px = 540     # the view that is judged in, 16 to 8192 pixels high
//
//   [[level]]
//   name = "fine"                   # unique, not empty
//   faces = 43000                   # target face count, at least 4; or "full": the input as is
//   switch_distance_m = 0.0         # this level is shown from this viewing distance on
//   a = 4.0                         # optional: Algorithm 1's constant for every preserved
//                                   # region on this level; absent, the mask file's own values
//
// Units: lengths in metres (the booth's unit everywhere), angles in degrees. Rules: 1 to 16
// levels; faces strictly decreasing, "full" only for level[0]; switch distances strictly
// increasing and level[0]'s exactly 0 (the finest level is shown from the camera on). Unknown
// keys are errors. Every key but `level` is optional, with the defaults of LodLadder below.
//
// Screen coverage. A crowd engine that switches by screen size rather than by distance gets the
// same switches as the share of the screen's height the avatar covers: with the camera's vertical
// field of view fov, the visible height at distance d is 2 d tan(fov/2), so an avatar of height H
// covers
//
//   c(d) = min(1, H / (2 d tan(fov / 2)))
//
// of the screen's height (1 at d = 0). The default ladder (fov 60 deg, H 1.75 m) switches at
// c(40 m) = 0.0379 and c(100 m) = 0.0152. This is a share of the height, the quantity MSFT_lod's
// MSFT_screencoverage hint describes in its loaders' practice; an engine that measures the share
// of the screen's area instead compares against c(d)^2 times the avatar's aspect.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "booth/config/config_error.hpp"

namespace booth::config {

inline constexpr std::size_t kMinLevelFaces = 4;
inline constexpr std::size_t kMaxLadderLevels = 16;

struct LodLadderLevel {
  std::string name;
  std::optional<std::size_t> faces;  // the target face count; nullopt: "full", the input as is
  double switch_distance_m = 0.0;    // shown from this viewing distance on, metres
  std::optional<double> a;           // Algorithm 1's constant on this level; nullopt: the mask's

  bool operator==(const LodLadderLevel&) const = default;
};

struct LodLadder {
  std::string name;
  double vertical_fov_deg = 60.0;  // a common game camera's vertical field of view
  double avatar_height_m = 1.75;   // an adult's height
  // The preset mask file, joined to the ladder file's folder on load (which checks that it is
  // there); empty: none.
  std::filesystem::path mask;
  // The level-switch check (core/lod.hpp): when set, every level must look like the one before
  // it at its switch distance with at least this SSIM, the two rendered in a view this many
  // pixels high (16:9, the ladder's field of view) as `booth crowd` checks them; a level that
  // does not is made again with more faces. nullopt: no check.
  std::optional<double> switch_ssim;
  int switch_view_height_px = 540;
  std::vector<LodLadderLevel> levels;

  bool operator==(const LodLadder&) const = default;
};

// The share of the screen's height the ladder's avatar covers at `distance_m` (formula above);
// 1 at distance 0. Precondition: distance_m >= 0 and the ladder valid.
[[nodiscard]] double screen_coverage(const LodLadder& ladder, double distance_m);

// The default ladder, the same as config/ladders/default.toml: the paper's crowd experiment,
// "fine" 43,000 faces from 0 m, "medium" 3,200 from 40 m (a = 1), "rough" 1,000 from 100 m
// (a = 0), no mask; fov 60 degrees, avatar 1.75 m. (boothd's own default, pipeline.ladder in
// booth_config.hpp, is config/ladders/crowd.toml instead: 1,200 / 800 faces, chosen by `booth
// crowd`.)
[[nodiscard]] LodLadder default_ladder();

// Parses and validates a ladder file. Throws ConfigError "<file>:<line>:<column>: <key> =
// <value>: <reason>" (for example "ladder.toml:14:9: level[2].faces = 0: must be at least 4") for
// a syntax error, a missing or unknown key, a wrong type, an out-of-range value, or levels out of
// order; a missing file is a ConfigError naming the path.
LodLadder load_lod_ladder(const std::filesystem::path& path);

// The same from text; `source_name` stands for the file name in messages and a relative `mask`
// is taken against `base_dir`.
LodLadder parse_lod_ladder(std::string_view text, std::string_view source_name,
                           const std::filesystem::path& base_dir = {});

}  // namespace booth::config
