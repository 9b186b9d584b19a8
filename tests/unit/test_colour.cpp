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

#include "booth/config/body_template.hpp"
#include "booth/core/avatar.hpp"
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

namespace booth::core {
namespace {

LoadedTemplate female_body() {
  const fs::path bodies = fs::path(BOOTH_TEST_DATA_DIR) / ".." / ".." / "config" / "bodies";
  return load_template(config::load_body_template(bodies / "female" / "female.toml"));
}

// The painted head through the avatar chain as boothd runs it (kHeadFrame, oriented).
TEST(AvatarColour, TheHeadKeepsItsColoursAndTheBodyTakesTheNecksSkinTone) {
  const PaintedIgea& p = igea();
  AvatarParams params;
  params.neck = NeckCut::kHeadFrame;
  params.orient_by_head_frame = true;
  params.head_frame.up_hint = Vec3d::UnitY();  // the bundled head is in the booth's frame
  params.head_frame.viewpoint = Vec3d(0.0, 0.0, 10.0);
  PreparedHead head = prepare_avatar_head(p.mesh, params, p.dark.colours);
  ASSERT_EQ(head.colours.size(), head.mesh.vertex_count());
  const LoadedTemplate body = female_body();
  const Avatar avatar = fuse_avatar_head(head, body, params);
  ASSERT_EQ(avatar.colours.size(), avatar.mesh.vertex_count());
  ASSERT_TRUE(avatar.report.skin_tone.has_value());
  // Measured on the neck, where the painting is skin.
  EXPECT_LT(delta_e76(*avatar.report.skin_tone, head_palette("dark").skin), 6.0);
  // The body away from the seam is the skin tone; the head above it keeps its painting.
  const AlignReport& a = avatar.report.align;
  const double neck_y = body.measured.centroid.y();  // the template's neck hole
  std::size_t body_far = 0, body_tone = 0;
  std::vector<double> head_errors;
  TriMesh aligned = head.mesh;
  for (Vec3f& q : aligned.positions) {
    q = (a.scale * (a.rotation * q.cast<double>()) + a.translation).cast<float>();
  }
  const VertexColours expected = transfer_colours(aligned, head.colours, avatar.mesh);
  for (std::size_t v = 0; v < avatar.mesh.vertex_count(); ++v) {
    const double y = avatar.mesh.positions[v].y();
    if (y < neck_y - 0.15) {
      ++body_far;
      body_tone += avatar.colours[v] == *avatar.report.skin_tone ? 1 : 0;
    } else if (y > neck_y + 0.06) {
      head_errors.push_back(delta_e76(avatar.colours[v], expected[v]));
    }
  }
  EXPECT_GT(body_far, 1000u);
  EXPECT_EQ(body_tone, body_far);
  ASSERT_GT(head_errors.size(), 1000u);
  std::sort(head_errors.begin(), head_errors.end());
  EXPECT_LT(head_errors[head_errors.size() * 99 / 100], 1.0);
  // Across the seam (within 1 cm of the neck hole: the painting has features above) no edge
  // jumps in colour.
  double worst = 0.0;
  for (const Face& f : avatar.mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t u = f[k], w = f[(k + 1) % 3];
      if (std::abs(avatar.mesh.positions[u].y() - neck_y) > 0.01) continue;
      worst = std::max(worst, delta_e76(avatar.colours[u], avatar.colours[w]));
    }
  }
  EXPECT_LT(worst, 6.0);
}

TEST(AvatarColour, AHeadWithoutColoursMakesAGreyAvatar) {
  AvatarParams params;
  params.neck = NeckCut::kHeadFrame;
  params.orient_by_head_frame = true;
  params.head_frame.up_hint = Vec3d::UnitY();  // the bundled head is in the booth's frame
  params.head_frame.viewpoint = Vec3d(0.0, 0.0, 10.0);
  const Avatar avatar = assemble_avatar(igea().mesh, female_body(), params);
  EXPECT_TRUE(avatar.colours.empty());
  EXPECT_FALSE(avatar.report.skin_tone.has_value());
  EXPECT_THROW((void)prepare_avatar_head(igea().mesh, params, VertexColours(3)),
               std::invalid_argument);
}

}  // namespace
}  // namespace booth::core
