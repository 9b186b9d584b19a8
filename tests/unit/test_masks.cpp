// SPDX-License-Identifier: Apache-2.0
// Preserved-region masks (the paper's Algorithm 1): the TOML mask file's parser and validator, and
// the per-vertex weights the simplifier reads. Every error message is checked whole, with the line
// and column counted by hand in the inline file above it.

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "booth/config/mask_file.hpp"
#include "booth/core/masks.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/mesh_io.hpp"
#include "test_support.hpp"

namespace booth {
namespace {

using config::ConfigError;
using config::MaskFile;
using config::parse_mask;
using config::RegionShape;

// The message of the ConfigError that parsing `text` as "mask.toml" throws.
std::string error_of(std::string_view text) {
  try {
    (void)parse_mask(text, "mask.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

// ---------------------------------------------------------------------------------------------
// Parsing: each shape, defaults.

TEST(MaskFile, ParsesSphereWithIntegersAndDefaultA) {
  const MaskFile m = parse_mask(R"([[region]]
name = "nose"
shape = "sphere"
center = [0, -170, 10.5]
radius = 45
)",
                                "mask.toml");
  ASSERT_EQ(m.regions.size(), 1u);
  const auto& r = m.regions[0];
  EXPECT_EQ(r.name, "nose");
  EXPECT_EQ(r.shape, RegionShape::kSphere);
  EXPECT_EQ(r.center, (std::array<double, 3>{0.0, -170.0, 10.5}));
  EXPECT_EQ(r.radius, 45.0);
  EXPECT_EQ(r.a, 4.0);  // the documented default when `a` is absent
}

TEST(MaskFile, ParsesEllipsoid) {
  const MaskFile m = parse_mask(R"([[region]]
name = "mouth"
shape = "ellipsoid"
center = [1.0, 2.0, 3.0]
radii = [0.5, 0.25, 2]
a = 2.5
)",
                                "mask.toml");
  ASSERT_EQ(m.regions.size(), 1u);
  const auto& r = m.regions[0];
  EXPECT_EQ(r.shape, RegionShape::kEllipsoid);
  EXPECT_EQ(r.center, (std::array<double, 3>{1.0, 2.0, 3.0}));
  EXPECT_EQ(r.radii, (std::array<double, 3>{0.5, 0.25, 2.0}));
  EXPECT_EQ(r.a, 2.5);
}

TEST(MaskFile, ParsesVerticesUpToTheLargestUint32) {
  const MaskFile m = parse_mask(R"([[region]]
name = "tag"
shape = "vertices"
vertices = [0, 7, 4294967295]
a = 0
)",
                                "mask.toml");
  ASSERT_EQ(m.regions.size(), 1u);
  const auto& r = m.regions[0];
  EXPECT_EQ(r.shape, RegionShape::kVertices);
  EXPECT_EQ(r.vertices, (std::vector<std::uint32_t>{0, 7, 4294967295u}));
  EXPECT_EQ(r.a, 0.0);
}

TEST(MaskFile, KeepsRegionsInFileOrder) {
  const MaskFile m = parse_mask(R"([[region]]
name = "b"
shape = "vertices"
vertices = [1]

[[region]]
name = "a"
shape = "sphere"
center = [0, 0, 0]
radius = 1
)",
                                "mask.toml");
  ASSERT_EQ(m.regions.size(), 2u);
  EXPECT_EQ(m.regions[0].name, "b");
  EXPECT_EQ(m.regions[1].name, "a");
}

TEST(MaskFile, EmptyFileAndCommentsOnlyGiveNoRegions) {
  EXPECT_TRUE(parse_mask("", "mask.toml").regions.empty());
  EXPECT_TRUE(parse_mask("# nothing preserved\n\n", "mask.toml").regions.empty());
  EXPECT_TRUE(parse_mask("region = []\n", "mask.toml").regions.empty());
}

// ---------------------------------------------------------------------------------------------
// Errors: "<file>:<line>:<column>: <key> = <value>: <reason>". A value's position is where the
// value starts; an unknown key's is the key's; a missing key's is its region's [[region]] header.

TEST(MaskFileErrors, NegativeRadius) {
  // Line 4 is `radius = -1`: the value starts at column 10. (The example in mask_file.hpp.)
  EXPECT_EQ(error_of(R"([[region]]
name = "nose"
shape = "sphere"
radius = -1
center = [0, 0, 0]
)"),
            "mask.toml:4:10: region[0].radius = -1: must be greater than 0");
}

TEST(MaskFileErrors, ZeroRadiusAsFloat) {
  // A float is echoed as a float, not as the integer it equals.
  EXPECT_EQ(error_of("[[region]]\nname = \"n\"\nshape = \"sphere\"\ncenter = [0, 0, 0]\n"
                     "radius = 0.0\n"),
            "mask.toml:5:10: region[0].radius = 0.0: must be greater than 0");
}

TEST(MaskFileErrors, UnknownKeyInRegion) {
  EXPECT_EQ(error_of(R"([[region]]
name = "nose"
shape = "sphere"
colour = "red"
center = [0, 0, 0]
radius = 1
)"),
            "mask.toml:4:1: region[0].colour = \"red\": unknown key (accepted: name, shape, a, "
            "center, radius, radii, vertices)");
}

TEST(MaskFileErrors, UnknownKeysReportTheFirstInTheFile) {
  // "zeta" sorts after "alpha" but comes first in the file.
  EXPECT_EQ(error_of("[[region]]\nzeta = 1\nalpha = 2\n"),
            "mask.toml:2:1: region[0].zeta = 1: unknown key (accepted: name, shape, a, center, "
            "radius, radii, vertices)");
}

TEST(MaskFileErrors, UnknownTopLevelKey) {
  EXPECT_EQ(error_of("version = 2\n"),
            "mask.toml:1:1: version = 2: unknown key (a mask file holds only frame and [[region]] "
            "tables)");
}

TEST(MaskFileErrors, KeyOfAnotherShape) {
  // Line 4 `radius = 3` on a vertices region: pointed at the key, column 1.
  EXPECT_EQ(error_of(R"([[region]]
name = "tag"
shape = "vertices"
radius = 3
vertices = [1, 2]
)"),
            "mask.toml:4:1: region[0].radius = 3: does not apply to shape \"vertices\" (its keys: "
            "name, shape, a, vertices)");
}

TEST(MaskFileErrors, UnknownShapeListsTheAcceptedOnes) {
  // Line 3 `shape = "cube"`: the value starts at column 9.
  EXPECT_EQ(error_of("[[region]]\nname = \"n\"\nshape = \"cube\"\n"),
            "mask.toml:3:9: region[0].shape = \"cube\": must be one of \"sphere\", \"ellipsoid\", "
            "\"vertices\"");
}

TEST(MaskFileErrors, MissingCenterPointsAtItsRegion) {
  // The second region's header is line 7, column 1.
  EXPECT_EQ(error_of(R"([[region]]
name = "a"
shape = "sphere"
center = [0, 0, 0]
radius = 1

[[region]]
name = "b"
shape = "sphere"
radius = 1
)"),
            "mask.toml:7:1: region[1].center = (missing): required for shape \"sphere\"");
}

TEST(MaskFileErrors, MissingNameAndShape) {
  EXPECT_EQ(error_of("[[region]]\nshape = \"sphere\"\n"),
            "mask.toml:1:1: region[0].name = (missing): every region needs a name");
  EXPECT_EQ(error_of("[[region]]\nname = \"n\"\n"),
            "mask.toml:1:1: region[0].shape = (missing): must be one of \"sphere\", "
            "\"ellipsoid\", \"vertices\"");
  EXPECT_EQ(error_of("[[region]]\nname = \"n\"\nshape = \"ellipsoid\"\ncenter = [0, 0, 0]\n"),
            "mask.toml:1:1: region[0].radii = (missing): required for shape \"ellipsoid\"");
}

TEST(MaskFileErrors, WrongTypes) {
  // `radius = "big"`: column 10; `name = 3`: column 8; `center = 5`: column 10.
  EXPECT_EQ(error_of("[[region]]\nname = \"n\"\nshape = \"sphere\"\ncenter = [0, 0, 0]\n"
                     "radius = \"big\"\n"),
            "mask.toml:5:10: region[0].radius = \"big\": must be a number");
  EXPECT_EQ(error_of("[[region]]\nname = 3\n"),
            "mask.toml:2:8: region[0].name = 3: must be a string");
  EXPECT_EQ(error_of("[[region]]\nname = \"n\"\nshape = \"sphere\"\ncenter = 5\nradius = 1\n"),
            "mask.toml:4:10: region[0].center = 5: must be an array of 3 numbers");
  EXPECT_EQ(error_of("[region]\nname = \"n\"\n"),
            "mask.toml:1:1: region = { name = \"n\" }: must be an array of tables: write "
            "[[region]]");
}

TEST(MaskFileErrors, BadVectors) {
  // `center = [0, 1]`: the array starts at column 10; `center = [0, nan, 0]`: nan at column 14;
  // `radii = [1, 1, 0]`: the 0 at column 16.
  EXPECT_EQ(error_of("[[region]]\nname = \"n\"\nshape = \"sphere\"\ncenter = [0, 1]\nradius = 1\n"),
            "mask.toml:4:10: region[0].center = [0, 1]: must be an array of 3 numbers, has 2");
  EXPECT_EQ(error_of("[[region]]\nname = \"n\"\nshape = \"sphere\"\ncenter = [0, nan, 0]\n"
                     "radius = 1\n"),
            "mask.toml:4:14: region[0].center[1] = nan: must be finite");
  EXPECT_EQ(error_of("[[region]]\nname = \"n\"\nshape = \"ellipsoid\"\ncenter = [0, 0, 0]\n"
                     "radii = [1, 1, 0]\n"),
            "mask.toml:5:16: region[0].radii[2] = 0: must be greater than 0");
}

TEST(MaskFileErrors, NegativeA) {
  EXPECT_EQ(error_of("[[region]]\nname = \"n\"\nshape = \"vertices\"\nvertices = [1]\na = -0.5\n"),
            "mask.toml:5:5: region[0].a = -0.5: must be at least 0");
  EXPECT_EQ(error_of("[[region]]\nname = \"n\"\nshape = \"vertices\"\nvertices = [1]\na = inf\n"),
            "mask.toml:5:5: region[0].a = inf: must be finite");
}

TEST(MaskFileErrors, VertexIndices) {
  // `vertices = [1, -2]`: the -2 starts at column 16.
  EXPECT_EQ(error_of("[[region]]\nname = \"n\"\nshape = \"vertices\"\nvertices = [1, -2]\n"),
            "mask.toml:4:16: region[0].vertices[1] = -2: must not be negative");
  EXPECT_EQ(error_of("[[region]]\nname = \"n\"\nshape = \"vertices\"\nvertices = [4294967296]\n"),
            "mask.toml:4:13: region[0].vertices[0] = 4294967296: must be less than 2^32");
  EXPECT_EQ(error_of("[[region]]\nname = \"n\"\nshape = \"vertices\"\nvertices = [1.5]\n"),
            "mask.toml:4:13: region[0].vertices[0] = 1.5: must be an integer vertex index");
  EXPECT_EQ(error_of("[[region]]\nname = \"n\"\nshape = \"vertices\"\nvertices = []\n"),
            "mask.toml:4:12: region[0].vertices = []: must not be empty");
}

TEST(MaskFileErrors, DuplicateAndEmptyNames) {
  // The second `name = "nose"` is on line 7, its value at column 8.
  EXPECT_EQ(error_of(R"([[region]]
name = "nose"
shape = "vertices"
vertices = [1]

[[region]]
name = "nose"
shape = "vertices"
vertices = [2]
)"),
            "mask.toml:7:8: region[1].name = \"nose\": duplicate name: region[0] has it already");
  EXPECT_EQ(error_of("[[region]]\nname = \"\"\n"),
            "mask.toml:2:8: region[0].name = \"\": must not be empty");
}

TEST(MaskFileErrors, LongValuesAreCutInTheEcho) {
  EXPECT_EQ(error_of("[[region]]\nname = \"n\"\nshape = \"sphere\"\n"
                     "center = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]\nradius = 1\n"),
            "mask.toml:4:10: region[0].center = [1, 2, 3, 4, 5, 6, 7, 8, ... (10 elements)]: must "
            "be an array of 3 numbers, has 10");
}

TEST(MaskFileErrors, SyntaxErrorGivesPositionAndTomlDescription) {
  // Line 2 `radius = ` ends before a value: toml++ stops at the newline, column 10.
  EXPECT_EQ(error_of("[[region]]\nradius = \n"),
            "mask.toml:2:10: syntax error: Error while parsing key-value pair: expected value, "
            "saw '\\n'");
}

TEST(MaskFileErrors, MissingFileNamesThePath) {
  const std::filesystem::path path = "/nonexistent-booth-dir/mask.toml";
  try {
    (void)config::load_mask_file(path);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "/nonexistent-booth-dir/mask.toml: cannot open mask file: No such file or "
                 "directory");
  }
}

TEST(MaskFile, LoadsFromFileWithThePathInMessages) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / "booth-test-masks-bad.toml";
  {
    std::ofstream out(path);
    out << "[[region]]\nname = \"n\"\nshape = \"sphere\"\ncenter = [0, 0, 0]\nradius = -1\n";
  }
  try {
    (void)config::load_mask_file(path);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              path.string() + ":5:10: region[0].radius = -1: must be greater than 0");
  }
  std::filesystem::remove(path);
}

// ---------------------------------------------------------------------------------------------
// Weights.

config::MaskRegion sphere(std::string name, std::array<double, 3> c, double r, double a) {
  config::MaskRegion region;
  region.name = std::move(name);
  region.shape = RegionShape::kSphere;
  region.center = c;
  region.radius = r;
  region.a = a;
  return region;
}

TEST(VertexPreserveWeights, SpherePicksTheLatticePointsWithinItsRadius) {
  // grid(10): vertex (i, j) at (i/10, j/10, 0), index j*11 + i. A sphere at (0.5, 0.5, 0) of
  // radius 0.25 holds (i-5)^2 + (j-5)^2 <= 6.25, i.e. <= 6 on the lattice: the centre (1), the
  // squared distances 1 (4), 2 (4), 4 (4) and 5 (8): 21 vertices. The next values, 8 and 9, are far
  // enough from 6.25 that float rounding of i/10 cannot move a vertex across.
  const core::TriMesh mesh = test::grid(10);
  MaskFile mask;
  mask.regions.push_back(sphere("s", {0.5, 0.5, 0.0}, 0.25, 4.0));
  const std::vector<float> w = core::vertex_preserve_weights(mesh, mask);
  ASSERT_EQ(w.size(), 121u);
  int count = 0;
  for (int j = 0; j <= 10; ++j) {
    for (int i = 0; i <= 10; ++i) {
      const bool in = (i - 5) * (i - 5) + (j - 5) * (j - 5) <= 6;
      EXPECT_EQ(w[static_cast<std::size_t>(j * 11 + i)], in ? 4.0f : core::kNotPreserved)
          << "i=" << i << " j=" << j;
      count += in ? 1 : 0;
    }
  }
  EXPECT_EQ(count, 21);
}

TEST(VertexPreserveWeights, EllipsoidIsAxisAligned) {
  // grid(10), ellipsoid at (0.5, 0.5, 0) with radii (0.35, 0.15, 1): with di = i-5, dj = j-5,
  // (di/3.5)^2 + (dj/1.5)^2 <= 1. dj = 0: |di| <= 3 (7 vertices); dj = +-1: (di/3.5)^2 <= 5/9,
  // |di| <= 2 (5 each); |dj| >= 2 is outside. 17 vertices, none of them near the boundary.
  const core::TriMesh mesh = test::grid(10);
  MaskFile mask;
  config::MaskRegion e;
  e.name = "e";
  e.shape = RegionShape::kEllipsoid;
  e.center = {0.5, 0.5, 0.0};
  e.radii = {0.35, 0.15, 1.0};
  e.a = 1.5;
  mask.regions.push_back(e);
  const std::vector<float> w = core::vertex_preserve_weights(mesh, mask);
  int count = 0;
  for (int j = 0; j <= 10; ++j) {
    for (int i = 0; i <= 10; ++i) {
      const int di = std::abs(i - 5), dj = std::abs(j - 5);
      const bool in = (dj == 0 && di <= 3) || (dj == 1 && di <= 2);
      EXPECT_EQ(w[static_cast<std::size_t>(j * 11 + i)], in ? 1.5f : core::kNotPreserved)
          << "i=" << i << " j=" << j;
      count += in ? 1 : 0;
    }
  }
  EXPECT_EQ(count, 17);
}

TEST(VertexPreserveWeights, OverlapTakesTheLargestA) {
  // grid(2): vertex k = 3j + i at (i/2, j/2, 0).
  //   sphere A at (0, 0, 0), r 0.6, a 1: vertices 0, 1, 3 (4 is at 0.707)
  //   sphere B at (0.5, 0, 0), r 0.55, a 3: vertices 0, 1, 2, 4 (3 and 5 are at 0.707)
  //   vertices C {3, 4, 8}, a 2
  // so 0, 1, 2, 4 -> 3 (B beats A and C), 3 -> 2 (C beats A), 8 -> 2, and 5, 6, 7 stay outside.
  const core::TriMesh mesh = test::grid(2);
  MaskFile mask;
  mask.regions.push_back(sphere("A", {0.0, 0.0, 0.0}, 0.6, 1.0));
  mask.regions.push_back(sphere("B", {0.5, 0.0, 0.0}, 0.55, 3.0));
  config::MaskRegion c;
  c.name = "C";
  c.shape = RegionShape::kVertices;
  c.vertices = {3, 4, 8};
  c.a = 2.0;
  mask.regions.push_back(c);
  const float o = core::kNotPreserved;
  EXPECT_EQ(core::vertex_preserve_weights(mesh, mask),
            (std::vector<float>{3, 3, 3, 2, 3, o, o, o, 2}));
}

TEST(VertexPreserveWeights, ZeroAIsPreservedAndNoRegionsPreserveNothing) {
  const core::TriMesh mesh = test::grid(2);
  EXPECT_EQ(core::vertex_preserve_weights(mesh, MaskFile{}),
            std::vector<float>(9, core::kNotPreserved));
  MaskFile mask;
  mask.regions.push_back(sphere("z", {0.0, 0.0, 0.0}, 0.1, 0.0));
  const std::vector<float> w = core::vertex_preserve_weights(mesh, mask);
  EXPECT_EQ(w[0], 0.0f);
  EXPECT_EQ(w[1], core::kNotPreserved);
}

TEST(VertexPreserveWeights, VertexOutOfRangeNamesRegionAndIndex) {
  const core::TriMesh mesh = test::grid(9);  // 10 x 10 = 100 vertices
  MaskFile mask;
  config::MaskRegion r;
  r.name = "chin";
  r.shape = RegionShape::kVertices;
  r.vertices = {5, 99, 123};
  mask.regions.push_back(r);
  try {
    (void)core::vertex_preserve_weights(mesh, mask);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "region 'chin': vertex 123 is out of range: the mesh has 100 vertices");
  }
}

// ---------------------------------------------------------------------------------------------
// The shipped face mask on the bundled head scan.

TEST(IgeaFaceMask, LoadsAndCoversTheFace) {
  const MaskFile mask =
      config::load_mask_file(test::data_path("../../config/masks/igea-face.toml"));
  ASSERT_EQ(mask.regions.size(), 4u);
  EXPECT_EQ(mask.regions[0].name, "nose");
  EXPECT_EQ(mask.regions[1].name, "right_eye");
  EXPECT_EQ(mask.regions[2].name, "left_eye");
  EXPECT_EQ(mask.regions[3].name, "mouth");

  const core::TriMesh mesh = core::read_mesh(test::data_path("igea-head.ply"));
  ASSERT_EQ(mesh.vertex_count(), 134345u);
  const std::vector<float> w = core::vertex_preserve_weights(mesh, mask);
  std::size_t preserved = 0;
  for (float x : w) {
    if (x == core::kNotPreserved) continue;
    EXPECT_EQ(x, 4.0f);
    ++preserved;
  }
  // 8613 vertices (6.4 %): the count the mask file's header states, found when the regions were
  // fitted (an independent Python evaluation of the same ellipsoids in double precision agreed).
  EXPECT_EQ(preserved, 8613u);
}

}  // namespace
}  // namespace booth
