// SPDX-License-Identifier: Apache-2.0
// The board profiles in config/profiles/: each loads over the code defaults, passes the checks
// boothd runs before opening any device, and its figures fit the memory it promises.

#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <filesystem>

#include "booth/config/booth_config.hpp"
#include "booth/core/simplify.hpp"

namespace {

namespace fs = std::filesystem;
using booth::config::BoothConfig;

fs::path config_dir() {
  return fs::path(BOOTH_TEST_DATA_DIR).parent_path().parent_path() / "config";
}

BoothConfig load_profile(const char* name) {
  BoothConfig c = booth::config::default_booth_config(config_dir());
  booth::config::apply_booth_config_file(c, config_dir() / "profiles" / name);
  return c;
}

// The profile's values, as its comments explain them.
TEST(Profiles, Pi4TwoGigabytesLoadsWithItsValues) {
  const BoothConfig c = load_profile("pi4-2gb.toml");
  EXPECT_EQ(c.camera.width, 320);
  EXPECT_EQ(c.camera.height, 240);
  EXPECT_DOUBLE_EQ(c.recon.voxel_mm, 2.0);
  EXPECT_DOUBLE_EQ(c.recon.volume_m, 0.32);
  EXPECT_EQ(c.recon.threads, 2);
  EXPECT_EQ(c.memory.budget_mb, 160);
  // Only those keys: everything else keeps the code's defaults.
  BoothConfig expected = booth::config::default_booth_config(config_dir());
  expected.camera.width = 320;
  expected.camera.height = 240;
  expected.recon.voxel_mm = 2.0;
  expected.recon.volume_m = 0.32;
  expected.recon.threads = 2;
  expected.memory.budget_mb = 160;
  EXPECT_EQ(c, expected);
}

TEST(Profiles, Pi4TwoGigabytesPassesTheChecks) {
  const BoothConfig c = load_profile("pi4-2gb.toml");
  // The default mask preset is a file of the source tree's config/ (wt-masks); the check below
  // needs every preset the settings name to exist.
  if (!fs::is_regular_file(c.pipeline.mask_preset)) {
    GTEST_SKIP() << c.pipeline.mask_preset << " is not in this tree";
  }
  EXPECT_NO_THROW(booth::config::check_booth_config(c));
}

// The TSDF volume (4 bytes a voxel: int16 TSDF + uint16 weight, core/recon.hpp) of 160^3 voxels is
// 15.6 MiB; with the simplifier's working set for the bundled head scan (134,345 vertices,
// 268,686 faces, the largest mesh of a scan's chain) it stays inside the 160 MiB budget.
TEST(Profiles, Pi4TwoGigabytesVolumeAndSimplifierFitTheBudget) {
  const BoothConfig c = load_profile("pi4-2gb.toml");
  const auto n =
      static_cast<std::size_t>(std::lround(c.recon.volume_m * 1000.0 / c.recon.voxel_mm));
  EXPECT_EQ(n, 160u);
  const std::size_t volume = n * n * n * 4;
  EXPECT_EQ(volume, 16'384'000u);
  const std::size_t budget = static_cast<std::size_t>(c.memory.budget_mb) << 20;
  const std::size_t simplify = booth::core::working_set_bytes(134'345, 268'686);
  EXPECT_LT(volume + simplify, budget) << "volume " << volume << " + simplifier " << simplify;
}

}  // namespace
