// SPDX-License-Identifier: Apache-2.0
// The LOD ladder's TOML parser and validator (config/lod_ladder.hpp) and its screen coverage.
// Every error message is checked whole, with the line and column counted by hand in the inline
// file above it: a value's position is where the value starts, an unknown key's is the key's, a
// missing key's is its table's header.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <string_view>

#include "booth/config/lod_ladder.hpp"
#include "test_support.hpp"

namespace booth {
namespace {

using config::ConfigError;
using config::LodLadder;
using config::parse_lod_ladder;

namespace fs = std::filesystem;

std::string error_of(std::string_view text, const fs::path& base_dir = {}) {
  try {
    (void)parse_lod_ladder(text, "ladder.toml", base_dir);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

// Three levels; line numbers below are this text's.
constexpr std::string_view kThreeLevels = R"(name = "test"

[[level]]
name = "fine"
faces = "full"
switch_distance_m = 0

[[level]]
name = "medium"
faces = 3200
switch_distance_m = 40.0

[[level]]
name = "rough"
faces = 1000
switch_distance_m = 100
a = 0.5
)";

fs::path source_dir() {
  return fs::path(BOOTH_TEST_DATA_DIR).parent_path().parent_path();
}

// ---------------------------------------------------------------------------------------------
// Parsing and the defaults.

TEST(LodLadder, ParsesLevelsInOrderWithIntegersAndFull) {
  const LodLadder l = parse_lod_ladder(kThreeLevels, "ladder.toml");
  EXPECT_EQ(l.name, "test");
  EXPECT_EQ(l.vertical_fov_deg, 60.0);  // the code's defaults, as the file leaves them out
  EXPECT_EQ(l.avatar_height_m, 1.75);
  EXPECT_TRUE(l.mask.empty());
  ASSERT_EQ(l.levels.size(), 3u);
  EXPECT_EQ(l.levels[0].name, "fine");
  EXPECT_FALSE(l.levels[0].faces.has_value());  // "full"
  EXPECT_EQ(l.levels[1].faces, 3200u);
  EXPECT_EQ(l.levels[1].switch_distance_m, 40.0);
  EXPECT_FALSE(l.levels[1].a.has_value());
  EXPECT_EQ(l.levels[2].switch_distance_m, 100.0);  // an integer where a number goes
  EXPECT_EQ(l.levels[2].a, 0.5);
}

// Three levels of these face counts, switching at the paper's 40 and 100.
void expect_three_levels(const LodLadder& l, std::size_t medium, std::size_t rough) {
  ASSERT_EQ(l.levels.size(), 3u);
  EXPECT_EQ(l.levels[0].faces, 43000u);
  EXPECT_EQ(l.levels[1].faces, medium);
  EXPECT_EQ(l.levels[2].faces, rough);
  EXPECT_EQ(l.levels[1].switch_distance_m, 40.0);
  EXPECT_EQ(l.levels[2].switch_distance_m, 100.0);
}

TEST(LodLadder, TheBundledDefaultFileIsTheCodesDefault) {
  const LodLadder file = config::load_lod_ladder(source_dir() / "config/ladders/default.toml");
  EXPECT_EQ(file, config::default_ladder());
  // The paper's crowd experiment: 43,261 / 3,216 / 1,046 faces, switching at 40 and 100.
  EXPECT_EQ(file.name, "paper");
  expect_three_levels(file, 3200, 1000);
  // The appliance's (boothd's pipeline.ladder default): the paper's distances, the booth's face
  // counts.
  const LodLadder crowd = config::load_lod_ladder(source_dir() / "config/ladders/crowd.toml");
  EXPECT_EQ(crowd.name, "crowd");
  expect_three_levels(crowd, 1200, 800);
}

TEST(LodLadder, MaskIsFoundBesideTheLadder) {
  const fs::path dir =
      fs::temp_directory_path() / ("booth_test_ladder_mask_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "masks");
  std::ofstream(dir / "masks/face.toml") << "";
  const fs::path ladder = dir / "ladder.toml";
  std::ofstream(ladder) << "mask = \"masks/face.toml\"\n"
                           "[[level]]\nname = \"x\"\nfaces = 10\nswitch_distance_m = 0\n";
  EXPECT_EQ(config::load_lod_ladder(ladder).mask, dir / "masks/face.toml");
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// Screen coverage: c(d) = min(1, H / (2 d tan(fov/2))).

TEST(LodLadder, ScreenCoverageFollowsTheFormula) {
  const LodLadder l = config::default_ladder();
  // 1.75 / (2 * 40 * tan(30 deg)) = 1.75 / 46.18802 = 0.0378886.
  EXPECT_NEAR(config::screen_coverage(l, 40.0), 1.75 / (80.0 * std::tan(std::numbers::pi / 6)),
              1e-15);
  EXPECT_NEAR(config::screen_coverage(l, 40.0), 0.0378886, 1e-7);
  EXPECT_NEAR(config::screen_coverage(l, 100.0), 0.0151554, 1e-7);
  // Inside 2 d tan(30 deg) = 1.75, i.e. d < 1.5155 m, the avatar fills the screen's height.
  EXPECT_EQ(config::screen_coverage(l, 0.0), 1.0);
  EXPECT_EQ(config::screen_coverage(l, 1.5), 1.0);
  EXPECT_LT(config::screen_coverage(l, 1.6), 1.0);
  // Twice as far, half the coverage.
  EXPECT_NEAR(config::screen_coverage(l, 80.0), config::screen_coverage(l, 40.0) / 2, 1e-15);
}

// ---------------------------------------------------------------------------------------------
// Errors.

TEST(LodLadderErrors, ZeroFacesIsTheHeadersExample) {
  // Line 14 is `faces = 0` in level[2]: the value starts at column 9.
  EXPECT_EQ(error_of(R"(name = "x"

[[level]]
name = "fine"
faces = 43000
switch_distance_m = 0

[[level]]
name = "medium"
faces = 3200
switch_distance_m = 40

[[level]]
faces = 0
name = "rough"
switch_distance_m = 100
)"),
            "ladder.toml:14:9: level[2].faces = 0: must be at least 4");
}

TEST(LodLadderErrors, FacesMustDecrease) {
  // Line 5 `faces = 3200` after level[0]'s 3000.
  EXPECT_EQ(error_of("[[level]]\nname = \"a\"\nfaces = 3000\nswitch_distance_m = 0\n"
                     "[[level]]\nname = \"b\"\nfaces = 3200\nswitch_distance_m = 40\n"),
            "ladder.toml:7:9: level[1].faces = 3200: must be less than level[0].faces (3000)");
}

TEST(LodLadderErrors, FullOnlyForTheFirstLevel) {
  EXPECT_EQ(error_of("[[level]]\nname = \"a\"\nfaces = 3000\nswitch_distance_m = 0\n"
                     "[[level]]\nname = \"b\"\nfaces = \"full\"\nswitch_distance_m = 40\n"),
            "ladder.toml:7:9: level[1].faces = \"full\": only level[0] may be \"full\": each level "
            "must have fewer faces than the one before");
}

TEST(LodLadderErrors, FacesOfTheWrongType) {
  EXPECT_EQ(error_of("[[level]]\nname = \"a\"\nfaces = 1.5\nswitch_distance_m = 0\n"),
            "ladder.toml:3:9: level[0].faces = 1.5: must be an integer or \"full\"");
  EXPECT_EQ(error_of("[[level]]\nname = \"a\"\nfaces = \"all\"\nswitch_distance_m = 0\n"),
            "ladder.toml:3:9: level[0].faces = \"all\": must be an integer or \"full\"");
  EXPECT_EQ(error_of("[[level]]\nname = \"a\"\nfaces = 4294967296\nswitch_distance_m = 0\n"),
            "ladder.toml:3:9: level[0].faces = 4294967296: must be less than 2^32");
}

TEST(LodLadderErrors, DistancesMustIncrease) {
  // kThreeLevels with the rough level at 40 m, like the medium one: line 16, column 21.
  std::string text(kThreeLevels);
  text.replace(text.find("switch_distance_m = 100"), 23, "switch_distance_m = 40");
  EXPECT_EQ(error_of(text),
            "ladder.toml:16:21: level[2].switch_distance_m = 40: must be greater than "
            "level[1].switch_distance_m (40.0)");
}

TEST(LodLadderErrors, TheFirstLevelStartsAtTheCamera) {
  EXPECT_EQ(error_of("[[level]]\nname = \"a\"\nfaces = 100\nswitch_distance_m = 5.0\n"),
            "ladder.toml:4:21: level[0].switch_distance_m = 5.0: must be 0: the finest level is "
            "shown from the camera on");
}

TEST(LodLadderErrors, DistanceMustBeANumber) {
  EXPECT_EQ(error_of("[[level]]\nname = \"a\"\nfaces = 100\nswitch_distance_m = \"near\"\n"),
            "ladder.toml:4:21: level[0].switch_distance_m = \"near\": must be a number");
  EXPECT_EQ(error_of("[[level]]\nname = \"a\"\nfaces = 100\nswitch_distance_m = nan\n"),
            "ladder.toml:4:21: level[0].switch_distance_m = nan: must be finite");
}

TEST(LodLadderErrors, UnknownKeys) {
  EXPECT_EQ(error_of("units = \"feet\"\n"),
            "ladder.toml:1:1: units = \"feet\": unknown key (accepted: name, vertical_fov_deg, "
            "avatar_height_m, mask, switch_ssim, switch_view_height_px, level)");
  // A typo in a level: `switch_distance` without its unit.
  EXPECT_EQ(error_of("[[level]]\nname = \"a\"\nfaces = 100\nswitch_distance = 0\n"),
            "ladder.toml:4:1: level[0].switch_distance = 0: unknown key (accepted: name, faces, "
            "switch_distance_m, a)");
}

TEST(LodLadderErrors, MissingKeysPointAtTheirLevel) {
  // The second level's header is line 5; it has no faces.
  EXPECT_EQ(error_of("[[level]]\nname = \"a\"\nfaces = 100\nswitch_distance_m = 0\n"
                     "[[level]]\nname = \"b\"\nswitch_distance_m = 40\n"),
            "ladder.toml:5:1: level[1].faces = (missing): every level needs a face count (an "
            "integer, or \"full\")");
  EXPECT_EQ(error_of("[[level]]\nfaces = 100\nswitch_distance_m = 0\n"),
            "ladder.toml:1:1: level[0].name = (missing): every level needs a name");
  EXPECT_EQ(error_of("[[level]]\nname = \"a\"\nfaces = 100\n"),
            "ladder.toml:1:1: level[0].switch_distance_m = (missing): every level needs the "
            "viewing distance it is shown from, in metres");
}

TEST(LodLadderErrors, NoLevels) {
  EXPECT_EQ(error_of("name = \"empty\"\n"),
            "ladder.toml:1:1: level = (missing): a ladder needs at least one [[level]] table");
  EXPECT_EQ(error_of("level = 3\n"),
            "ladder.toml:1:9: level = 3: must be an array of tables: write [[level]]");
}

TEST(LodLadderErrors, TooManyLevels) {
  std::string text;
  for (int i = 0; i < 17; ++i) {
    text += "[[level]]\nname = \"l" + std::to_string(i) +
            "\"\nfaces = " + std::to_string(100000 - i) +
            "\nswitch_distance_m = " + std::to_string(i) + "\n";
  }
  EXPECT_EQ(error_of(text).substr(0, 37), "ladder.toml:1:1: level = [{ faces = 1");
  EXPECT_NE(error_of(text).find(": has 17 levels, at most 16 are allowed"), std::string::npos);
}

TEST(LodLadderErrors, DuplicateAndEmptyNames) {
  EXPECT_EQ(error_of("[[level]]\nname = \"a\"\nfaces = 100\nswitch_distance_m = 0\n"
                     "[[level]]\nname = \"a\"\nfaces = 50\nswitch_distance_m = 40\n"),
            "ladder.toml:6:8: level[1].name = \"a\": duplicate name: level[0] has it already");
  EXPECT_EQ(error_of("[[level]]\nname = \"\"\nfaces = 100\nswitch_distance_m = 0\n"),
            "ladder.toml:2:8: level[0].name = \"\": must not be empty");
}

TEST(LodLadderErrors, NegativeA) {
  EXPECT_EQ(error_of("[[level]]\nname = \"a\"\nfaces = 100\nswitch_distance_m = 0\na = -1\n"),
            "ladder.toml:5:5: level[0].a = -1: must be at least 0");
}

TEST(LodLadderErrors, CameraAndAvatar) {
  constexpr std::string_view kLevel =
      "[[level]]\nname = \"a\"\nfaces = 100\nswitch_distance_m = 0\n";
  EXPECT_EQ(error_of("vertical_fov_deg = 180\n" + std::string(kLevel)),
            "ladder.toml:1:20: vertical_fov_deg = 180: must be greater than 0 and less than 180 "
            "(degrees)");
  EXPECT_EQ(error_of("avatar_height_m = 0.0\n" + std::string(kLevel)),
            "ladder.toml:1:19: avatar_height_m = 0.0: must be greater than 0");
}

TEST(LodLadder, TheSwitchCheck) {
  constexpr std::string_view kLevel =
      "[[level]]\nname = \"a\"\nfaces = 100\nswitch_distance_m = 0\n";
  const config::LodLadder none = config::parse_lod_ladder(kLevel, "ladder.toml");
  EXPECT_FALSE(none.switch_ssim.has_value());
  EXPECT_EQ(none.switch_view_height_px, 540);
  const config::LodLadder l = config::parse_lod_ladder(
      "switch_ssim = 0.97\nswitch_view_height_px = 1080\n" + std::string(kLevel), "ladder.toml");
  EXPECT_EQ(l.switch_ssim, 0.97);
  EXPECT_EQ(l.switch_view_height_px, 1080);
  const config::LodLadder crowd =
      config::load_lod_ladder(source_dir() / "config/ladders/crowd.toml");
  EXPECT_EQ(crowd.switch_ssim, 0.97);  // boothd's ladder checks its switches
}

TEST(LodLadderErrors, SwitchCheck) {
  constexpr std::string_view kLevel =
      "[[level]]\nname = \"a\"\nfaces = 100\nswitch_distance_m = 0\n";
  EXPECT_EQ(error_of("switch_ssim = 0\n" + std::string(kLevel)),
            "ladder.toml:1:15: switch_ssim = 0: must be greater than 0 and at most 1");
  EXPECT_EQ(error_of("switch_ssim = 1.5\n" + std::string(kLevel)),
            "ladder.toml:1:15: switch_ssim = 1.5: must be greater than 0 and at most 1");
  EXPECT_EQ(error_of("switch_view_height_px = 12\n" + std::string(kLevel)),
            "ladder.toml:1:25: switch_view_height_px = 12: must be a whole number of pixels from "
            "16 to 8192");
  EXPECT_EQ(error_of("switch_view_height_px = 540.5\n" + std::string(kLevel)),
            "ladder.toml:1:25: switch_view_height_px = 540.5: must be a whole number of pixels "
            "from 16 to 8192");
}

TEST(LodLadderErrors, MaskThatIsNotThere) {
  EXPECT_EQ(error_of("mask = \"nowhere.toml\"\n", "/no/such/dir"),
            "ladder.toml:1:8: mask = \"nowhere.toml\": no such file (looked for "
            "/no/such/dir/nowhere.toml)");
}

TEST(LodLadderErrors, SyntaxError) {
  EXPECT_EQ(error_of("[[level]]\nname = \"a\nfaces = 3\n").substr(0, 29),
            "ladder.toml:2:10: syntax erro");
}

TEST(LodLadderErrors, MissingFile) {
  try {
    (void)config::load_lod_ladder("/no/such/ladder.toml");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "/no/such/ladder.toml: cannot open ladder file: No such file or directory");
  }
}

}  // namespace
}  // namespace booth
