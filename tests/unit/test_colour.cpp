// SPDX-License-Identifier: Apache-2.0
// Per-vertex colour (core/colour.hpp) and the painted head (core/paint.hpp): CIELAB against
// published values, colours through PLY files, and the bundled head painted where a face has its
// features.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>

#include "booth/core/colour.hpp"
#include "booth/core/head_frame.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/paint.hpp"
#include "test_support.hpp"

namespace booth::core {
namespace {

namespace fs = std::filesystem;

// A fresh folder of its own, removed at the end.
struct TempDir {
  TempDir() : path_(fs::temp_directory_path() / ("booth-colour-" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

TEST(Colour, LabOfKnownColours) {
  // sRGB white, black and primaries in CIELAB (D65): the standard conversion's values.
  const Lab white = to_lab({255, 255, 255});
  EXPECT_NEAR(white.l, 100.0, 0.01);
  EXPECT_NEAR(white.a, 0.0, 0.01);
  EXPECT_NEAR(white.b, 0.0, 0.01);
  const Lab black = to_lab({0, 0, 0});
  EXPECT_NEAR(black.l, 0.0, 1e-9);
  const Lab red = to_lab({255, 0, 0});
  EXPECT_NEAR(red.l, 53.24, 0.02);
  EXPECT_NEAR(red.a, 80.09, 0.05);
  EXPECT_NEAR(red.b, 67.20, 0.05);
  const Lab blue = to_lab({0, 0, 255});
  EXPECT_NEAR(blue.l, 32.30, 0.02);
  EXPECT_NEAR(blue.a, 79.19, 0.05);
  EXPECT_NEAR(blue.b, -107.86, 0.05);
  const Lab grey = to_lab({119, 119, 119});  // 18% grey is near L* 50
  EXPECT_NEAR(grey.l, 50.0, 0.5);
}

TEST(Colour, DeltaE76IsTheDistanceInLab) {
  EXPECT_DOUBLE_EQ(delta_e76({10, 20, 30}, {10, 20, 30}), 0.0);
  EXPECT_NEAR(delta_e76({255, 255, 255}, {0, 0, 0}), 100.0, 0.01);
  EXPECT_NEAR(delta_e76({255, 0, 0}, {0, 0, 255}), delta_e76({0, 0, 255}, {255, 0, 0}), 1e-12);
  EXPECT_LT(delta_e76({128, 128, 128}, {129, 128, 128}), 1.0);  // one step: not seen
}

TEST(Colour, MixBlendsAndClamps) {
  EXPECT_EQ(mix({0, 0, 0}, {200, 100, 50}, 0.5), (Rgb8{100, 50, 25}));
  EXPECT_EQ(mix({1, 2, 3}, {200, 100, 50}, -1.0), (Rgb8{1, 2, 3}));
  EXPECT_EQ(mix({1, 2, 3}, {200, 100, 50}, 2.0), (Rgb8{200, 100, 50}));
}

TEST(Colour, ThroughPlyFiles) {
  const TempDir dir;
  const TriMesh m = test::icosphere(1);
  VertexColours c(m.vertex_count());
  for (std::size_t v = 0; v < c.size(); ++v) {
    c[v] = {static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(255 - v), 7};
  }
  for (const bool binary : {true, false}) {
    const fs::path p = dir.path() / (binary ? "b.ply" : "a.ply");
    write_coloured_mesh(p, m, c, binary);
    const ColouredMesh back = read_coloured_mesh(p);
    EXPECT_EQ(back.mesh.faces, m.faces);
    EXPECT_EQ(back.colours, c);
  }
  // A mesh without colour reads with none; a wrong count and a format without colour are refused.
  write_mesh(dir.path() / "grey.ply", m);
  EXPECT_TRUE(read_coloured_mesh(dir.path() / "grey.ply").colours.empty());
  VertexColours short_one(c.begin(), c.end() - 1);
  EXPECT_THROW(write_coloured_mesh(dir.path() / "x.ply", m, short_one), std::invalid_argument);
  EXPECT_THROW(write_coloured_mesh(dir.path() / "x.obj", m, c), MeshIoError);
  EXPECT_FALSE(fs::exists(dir.path() / "x.ply"));
}

// The bundled head in the booth's frame, its head frame and its painting.
struct PaintedIgea {
  TriMesh mesh;
  HeadFrame frame;
  PaintedHead light, dark;
};

const PaintedIgea& igea() {
  static const PaintedIgea p = [] {
    PaintedIgea out;
    out.mesh = read_mesh(fs::path(BOOTH_TEST_DATA_DIR) / "igea-head.ply");
    HeadFrameParams params;
    params.up_hint = Vec3d::UnitY();
    params.viewpoint = Vec3d(0.0, 0.0, 10.0);
    out.frame = head_frame(out.mesh, params).frame;
    out.light = paint_head(out.mesh, out.frame, head_palette("light"));
    out.dark = paint_head(out.mesh, out.frame, head_palette("dark"));
    return out;
  }();
  return p;
}

// The vertex on the face (the front-most within 0.006 head heights of the line along z) at head
// coordinates (x, y).
std::size_t face_vertex(const PaintedIgea& p, double x, double y) {
  std::size_t best = 0;
  double best_z = -std::numeric_limits<double>::infinity();
  for (std::size_t v = 0; v < p.mesh.vertex_count(); ++v) {
    const Vec3d q = to_head_coordinates(p.frame, p.mesh.positions[v].cast<double>());
    if (std::hypot(q.x() - x, q.y() - y) < 0.006 && q.z() > best_z) {
      best_z = q.z();
      best = v;
    }
  }
  return best;
}

std::size_t nearest_vertex(const TriMesh& m, const Vec3d& x) {
  std::size_t best = 0;
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    const double e = (m.positions[v].cast<double>() - x).squaredNorm();
    if (e < d) {
      d = e;
      best = v;
    }
  }
  return best;
}

TEST(PaintHead, TheFacesFeaturesWhereAFaceHasThem) {
  const PaintedIgea& p = igea();
  ASSERT_EQ(p.light.colours.size(), p.mesh.vertex_count());
  ASSERT_EQ(p.light.regions.size(), p.mesh.vertex_count());
  const HeadPalette& light = head_palette("light");
  EXPECT_EQ(p.light.regions[nearest_vertex(p.mesh, p.frame.nose_tip)], PaintRegion::kSkin);
  EXPECT_EQ(p.light.regions[nearest_vertex(p.mesh, p.frame.crown)], PaintRegion::kHair);
  EXPECT_EQ(p.light.regions[nearest_vertex(p.mesh, p.frame.chin)], PaintRegion::kSkin);
  for (const double side : {-1.0, 1.0}) {
    const std::size_t eye = face_vertex(p, side * 0.135, 0.43);
    EXPECT_EQ(p.light.regions[eye], PaintRegion::kPupil) << "eye at x " << side * 0.135;
    EXPECT_LT(delta_e76(p.light.colours[eye], light.pupil), 1.0);
    EXPECT_EQ(p.light.regions[face_vertex(p, side * 0.135 + side * 0.018, 0.43)],
              PaintRegion::kIris);
    EXPECT_EQ(p.light.regions[face_vertex(p, side * 0.135 + side * 0.045, 0.43)],
              PaintRegion::kSclera);
    EXPECT_EQ(p.light.regions[face_vertex(p, side * 0.135, 0.50)], PaintRegion::kBrows);
    // The ears stay skin under the hair's line.
    const Vec3d ear = from_head_coordinates(p.frame, Vec3d(side * 0.40, 0.40, -0.5));
    EXPECT_EQ(p.light.regions[nearest_vertex(p.mesh, ear)], PaintRegion::kSkin);
  }
  EXPECT_EQ(p.light.regions[face_vertex(p, 0.0, 0.165)], PaintRegion::kLips);
  EXPECT_EQ(p.light.regions[face_vertex(p, 0.0, 0.30)], PaintRegion::kSkin);  // below the nose
  // Most of the head is skin or hair; every region is there.
  std::size_t counts[7] = {};
  for (const PaintRegion r : p.light.regions) ++counts[static_cast<int>(r)];
  for (int k = 0; k < 7; ++k) EXPECT_GT(counts[k], 10u) << to_string(PaintRegion(k));
  EXPECT_GT(counts[0] + counts[1], 95 * p.mesh.vertex_count() / 100);
}

TEST(PaintHead, PalettesDifferAndTheSamePaintingComesTwice) {
  const PaintedIgea& p = igea();
  const std::size_t cheek = face_vertex(p, 0.2, 0.3);
  EXPECT_GT(delta_e76(p.light.colours[cheek], p.dark.colours[cheek]), 20.0);
  EXPECT_EQ(p.light.regions, p.dark.regions);  // the same places, other colours
  const PaintedHead again = paint_head(p.mesh, p.frame, head_palette("light"));
  EXPECT_EQ(again.colours, p.light.colours);
  // The skin has texture but stays the palette's skin: within a few dE of it on the forehead.
  const std::size_t forehead = face_vertex(p, 0.0, 0.65);
  EXPECT_LT(delta_e76(p.light.colours[forehead], head_palette("light").skin), 6.0);
}

TEST(PaintHead, AnUnknownPaletteNamesTheChoices) {
  try {
    (void)head_palette("green");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "no palette \"green\" (the choices: light, medium, dark)");
  }
  EXPECT_EQ(head_palettes().front().name, "light");
}

}  // namespace
}  // namespace booth::core
