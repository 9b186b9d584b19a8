// SPDX-License-Identifier: Apache-2.0
// The EGL renderer, PNG files, glb read-back and contact sheets (ui/renderer.hpp, image.hpp,
// contact_sheet.hpp). The golden images in tests/data/golden/ were rendered by this code on
// llvmpipe (Mesa 22.3.6, Debian 12) and checked by eye; a render passes when at most 0.5 % of its
// pixels differ from the golden by more than 24 levels in a channel (antialiasing and rounding
// on another CPU or Mesa build move edges, not shapes). On failure the render and a diff image
// are written to golden-failures/ in the test's working folder. BOOTH_UPDATE_GOLDEN=1 rewrites
// the goldens. Where no EGL display can be opened the render tests skip visibly.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include "booth/core/gltf_writer.hpp"
#include "booth/core/lod.hpp"
#include "booth/core/lod_library.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/storage/file_io.hpp"
#include "booth/ui/contact_sheet.hpp"
#include "booth/ui/image.hpp"
#include "booth/ui/renderer.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using booth::core::TriMesh;
using booth::core::Vec3f;
using booth::ui::Image;
using booth::ui::View;

void append(TriMesh& to, const TriMesh& from, const Vec3f& scale, const Vec3f& offset) {
  const auto base = static_cast<std::uint32_t>(to.positions.size());
  for (const Vec3f& p : from.positions) to.positions.push_back(p.cwiseProduct(scale) + offset);
  for (const auto& f : from.faces) to.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
}

// The unit cube [-1, 1]^3, 12 outward-facing triangles.
TriMesh cube() {
  TriMesh m;
  for (int i = 0; i < 8; ++i) {
    m.positions.emplace_back((i & 1) ? 1.f : -1.f, (i & 2) ? 1.f : -1.f, (i & 4) ? 1.f : -1.f);
  }
  m.faces = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
             {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

// A stand-in avatar in the booth's convention (metres, +Y up, facing +Z): a body 0.44 wide, 0.24
// deep and 1.3 tall, a head (radius 0.12) on top with a nose (4 cm) pointing +Z. Front, side and
// three-quarter look different: the body is wider than deep and the nose shows where +Z is.
TriMesh figure() {
  TriMesh m;
  append(m, cube(), {0.22f, 0.65f, 0.12f}, {0.0f, 0.65f, 0.0f});
  append(m, booth::test::icosphere(3), {0.12f, 0.12f, 0.12f}, {0.0f, 1.45f, 0.0f});
  append(m, cube(), {0.02f, 0.025f, 0.03f}, {0.0f, 1.44f, 0.13f});
  return m;
}

fs::path golden_path(const std::string& name) {
  return booth::test::data_path("golden/" + name + ".png");
}

// Compares `actual` with the golden `name`, within the tolerance at the top of this file.
void expect_golden(const Image& actual, const std::string& name) {
  const fs::path golden = golden_path(name);
  if (const char* update = std::getenv("BOOTH_UPDATE_GOLDEN"); update && *update == '1') {
    booth::ui::write_png(golden, actual);
    GTEST_SKIP() << "rewrote " << golden;
  }
  ASSERT_TRUE(fs::exists(golden)) << golden << " is missing (BOOTH_UPDATE_GOLDEN=1 writes it)";
  const Image expected = booth::ui::read_png(golden);
  const booth::ui::ImageDiff d = booth::ui::compare_images(actual, expected, 24);
  const std::size_t allowed = actual.rgba.size() / 4 / 200;  // 0.5 %
  if (d.same_size && d.differing_pixels <= allowed) return;
  const fs::path out = fs::current_path() / "golden-failures";
  fs::create_directories(out);
  booth::ui::write_png(out / (name + "-actual.png"), actual);
  if (d.same_size) booth::ui::write_png(out / (name + "-diff.png"), d.diff);
  ADD_FAILURE() << name << ": " << (d.same_size ? "" : "size differs; ") << d.differing_pixels
                << " pixels differ by more than 24 (allowed " << allowed << "), max "
                << d.max_channel_diff << ", mean " << d.mean_channel_diff << "; see " << out;
}

class Render : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    try {
      renderer_ = std::make_unique<booth::ui::Renderer>();
    } catch (const booth::ui::NoDisplayError& e) {
      skip_reason_ = e.what();
    }
  }
  static void TearDownTestSuite() { renderer_.reset(); }
  void SetUp() override {
    if (!renderer_ && booth::test::require_tools()) FAIL() << "no EGL display: " << skip_reason_;
    if (!renderer_) GTEST_SKIP() << "no EGL display: " << skip_reason_;
  }
  static booth::ui::Renderer& renderer() { return *renderer_; }

  static booth::ui::RenderOptions small(View v) {
    booth::ui::RenderOptions o;
    o.width = 160;
    o.height = 120;
    o.view = v;
    return o;
  }

 private:
  static inline std::unique_ptr<booth::ui::Renderer> renderer_;
  static inline std::string skip_reason_;
};

bool is_background(const Image& img, int x, int y, booth::ui::Rgb bg) {
  const std::uint8_t* p = img.pixel(x, y);
  return p[0] == bg.r && p[1] == bg.g && p[2] == bg.b;
}

TEST_F(Render, DescribesLlvmpipeOrAGpu) {
  EXPECT_FALSE(renderer().description().empty());
  std::printf("renderer: %s\n", renderer().description().c_str());
}

TEST_F(Render, GoldenFront) {
  expect_golden(renderer().render(figure(), small(View::kFront)), "figure-front");
}
TEST_F(Render, GoldenThreeQuarter) {
  expect_golden(renderer().render(figure(), small(View::kThreeQuarter)), "figure-three-quarter");
}
TEST_F(Render, GoldenSide) {
  expect_golden(renderer().render(figure(), small(View::kSide)), "figure-side");
}

TEST_F(Render, SameInputSamePixels) {
  const TriMesh m = figure();
  const Image a = renderer().render(m, small(View::kThreeQuarter));
  const Image b = renderer().render(m, small(View::kThreeQuarter));
  EXPECT_TRUE(a == b);
}

TEST_F(Render, FramingFitsTheBoxWithItsMargin) {
  // The figure is 1.57 m tall and 0.44 m wide: in a 160x120 front view its height sets the
  // scale, the 4 % margin leaves every border pixel background, and it fills most of the height.
  const booth::ui::RenderOptions o = small(View::kFront);
  const Image img = renderer().render(figure(), o);
  int top = img.height, bottom = -1;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      if (is_background(img, x, y, o.background)) continue;
      top = std::min(top, y);
      bottom = std::max(bottom, y);
      EXPECT_TRUE(x > 0 && y > 0 && x < img.width - 1 && y < img.height - 1) << x << "," << y;
    }
  }
  EXPECT_GE(bottom - top + 1, int(0.85 * img.height)) << top << ".." << bottom;
}

TEST_F(Render, SideViewShowsTheNoseOnTheLeft) {
  // The side camera sits on +X looking along -X, so the subject's front (+Z) is on the left of
  // the picture: at the nose's height the head reaches further left of the centre than right.
  const booth::ui::RenderOptions o = small(View::kSide);
  const Image img = renderer().render(figure(), o);
  int left = img.width, right = -1;
  for (int y = 0; y < img.height; ++y) {
    // Rows in the head (the upper eighth of the figure).
    if (y < img.height * 6 / 100 || y > img.height * 14 / 100) continue;
    for (int x = 0; x < img.width; ++x) {
      if (is_background(img, x, y, o.background)) continue;
      left = std::min(left, x);
      right = std::max(right, x);
    }
  }
  ASSERT_GT(right, left);
  EXPECT_GT(img.width / 2 - left, right - img.width / 2);
}

TEST_F(Render, ViewsDiffer) {
  const TriMesh m = figure();
  const Image front = renderer().render(m, small(View::kFront));
  const Image side = renderer().render(m, small(View::kSide));
  EXPECT_GT(booth::ui::compare_images(front, side, 24).differing_pixels, 500u);
}

TEST_F(Render, FromManyThreads) {
  const TriMesh m = figure();
  const Image expected = renderer().render(m, small(View::kSide));
  std::vector<std::thread> threads;
  std::vector<Image> got(4);
  for (std::size_t i = 0; i < got.size(); ++i) {
    threads.emplace_back([&, i] { got[i] = renderer().render(m, small(View::kSide)); });
  }
  for (auto& t : threads) t.join();
  for (const Image& g : got) EXPECT_TRUE(g == expected);
}

TEST_F(Render, TwoRenderersShareTheDisplay) {
  const TriMesh m = booth::test::icosphere(2);
  Image first;
  {
    booth::ui::Renderer other;
    first = other.render(m, small(View::kFront));
  }  // its context is gone; the display stays for the suite's renderer
  EXPECT_TRUE(renderer().render(m, small(View::kFront)) == first);
}

TEST_F(Render, RejectsBadInput) {
  EXPECT_THROW((void)renderer().render(TriMesh{}, small(View::kFront)), std::invalid_argument);
  booth::ui::RenderOptions o = small(View::kFront);
  o.width = 0;
  EXPECT_THROW((void)renderer().render(figure(), o), std::invalid_argument);
  TriMesh bad = booth::test::tetrahedron();
  bad.faces[0][1] = 99;
  EXPECT_THROW((void)renderer().render(bad, small(View::kFront)), std::invalid_argument);
  TriMesh flat;  // every vertex at one point: an empty frame
  flat.positions = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  flat.faces = {{0, 1, 2}};
  EXPECT_THROW((void)renderer().render(flat, small(View::kFront)), std::invalid_argument);
}

// The sizes a render target may have: each side 1..16384 and 2^25 pixels in all (16384x16384
// passed the side check and failed in the driver as "framebuffer incomplete").
TEST(RenderSize, SidesAndPixelsAreBounded) {
  EXPECT_EQ(booth::ui::render_size_problem(640, 480), "");
  EXPECT_EQ(booth::ui::render_size_problem(8192, 4096), "");
  EXPECT_EQ(booth::ui::render_size_problem(1, 16384), "");
  EXPECT_EQ(booth::ui::render_size_problem(0, 10), "each side must be 1..16384");
  EXPECT_EQ(booth::ui::render_size_problem(16385, 1), "each side must be 1..16384");
  EXPECT_EQ(booth::ui::render_size_problem(16384, 16384),
            "268435456 pixels, more than the 33554432 a render target may have (its 4x "
            "multisampled buffers take 32 bytes a pixel)");
}

// A three-level set with round numbers, so the sheet's captions are known: icospheres of 1,280,
// 320 and 80 faces (radius 0.15 m, on a 1.2 m tall box so the cells are portrait).
struct SmallSet {
  std::vector<TriMesh> meshes;
  std::vector<booth::ui::SheetLevel> levels;
  SmallSet() {
    for (const int subdivisions : {3, 2, 1}) {
      TriMesh m = booth::test::icosphere(subdivisions);
      booth::core::scale(m, 0.15f);
      meshes.push_back(std::move(m));
    }
    const char* names[] = {"fine", "medium", "rough"};
    const double rms[] = {0.0, 0.0021, 0.0083}, max[] = {0.0, 0.0064, 0.0201};
    const double from[] = {0.0, 40.0, 100.0};
    for (std::size_t i = 0; i < 3; ++i) {
      levels.push_back({names[i], meshes[i].faces.size(), rms[i], max[i], from[i], &meshes[i]});
    }
  }
};

TEST(ContactSheet, Captions) {
  const SmallSet s;
  EXPECT_EQ(
      booth::ui::caption_lines(s.levels[0], 0, 40.0),
      (std::vector<std::string>{"LOD0 fine", "1,280 faces", "error reference", "up to 40 m"}));
  EXPECT_EQ(booth::ui::caption_lines(s.levels[1], 1, 100.0),
            (std::vector<std::string>{"LOD1 medium", "320 faces", "RMS 2.10 mm  max 6.40 mm",
                                      "40 m to 100 m"}));
  EXPECT_EQ(booth::ui::caption_lines(s.levels[2], 2, 0.0),
            (std::vector<std::string>{"LOD2 rough", "80 faces", "RMS 8.30 mm  max 20.1 mm",
                                      "from 100 m"}));
}

TEST_F(Render, GoldenContactSheet) {
  const SmallSet s;
  booth::ui::SheetOptions o;
  o.cell_width = 80;
  o.cell_height = 80;
  o.title = "golden-set";
  const Image sheet = booth::ui::render_contact_sheet(renderer(), s.levels, o);
  EXPECT_EQ(sheet.width, booth::ui::sheet_width(3, o));
  EXPECT_EQ(sheet.height, booth::ui::sheet_height(o));
  EXPECT_EQ(sheet.width, 8 + 3 * 80 + 2 * 8 + 8);
  expect_golden(sheet, "sheet");
}

TEST(Png, RoundTripAndRepeatableBytes) {
  Image img(7, 5, 10, 20, 30);
  img.pixel(3, 2)[0] = 250;
  img.pixel(6, 4)[3] = 0;
  const std::string bytes = booth::ui::encode_png(img);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
  EXPECT_EQ(bytes, booth::ui::encode_png(img));
  EXPECT_TRUE(booth::ui::decode_png(bytes) == img);
}

TEST(Png, RejectsGarbageAndTruncation) {
  EXPECT_THROW((void)booth::ui::decode_png("not a png"), booth::ui::PngError);
  const std::string bytes = booth::ui::encode_png(Image(64, 64, 1, 2, 3));
  EXPECT_THROW((void)booth::ui::decode_png(bytes.substr(0, bytes.size() / 2)), booth::ui::PngError);
  EXPECT_THROW((void)booth::ui::encode_png(Image{}), booth::ui::PngError);
  EXPECT_THROW((void)booth::ui::read_png("/nonexistent/x.png"), booth::ui::PngError);
}

TEST(ImageDiff, CountsPixelsOverTheThreshold) {
  Image a(4, 4, 100, 100, 100), b = a;
  b.pixel(1, 1)[0] = 110;  // within 24
  b.pixel(2, 2)[1] = 200;  // over
  const booth::ui::ImageDiff d = booth::ui::compare_images(a, b, 24);
  EXPECT_TRUE(d.same_size);
  EXPECT_EQ(d.differing_pixels, 1u);
  EXPECT_EQ(d.max_channel_diff, 100);
  EXPECT_EQ(d.diff.pixel(2, 2)[0], 228);
  EXPECT_FALSE(booth::ui::compare_images(a, Image(4, 5), 24).same_size);
}

TEST(Glb, DecodeGivesBackWhatEncodeWrote) {
  const TriMesh m = figure();
  const TriMesh back = booth::core::decode_glb(booth::core::encode_glb(m, "figure"));
  EXPECT_EQ(back.positions, m.positions);
  EXPECT_EQ(back.faces, m.faces);
  EXPECT_THROW((void)booth::core::decode_glb("glTF garbage"), booth::core::MeshIoError);
  EXPECT_THROW((void)booth::core::decode_glb(booth::core::encode_glb(m, "figure"), 1),
               booth::core::MeshIoError);
}

TEST(Glb, DecodeGivesBackTheColoursEncodeWrote) {
  const TriMesh m = figure();
  booth::core::VertexColours colours(m.positions.size());
  for (std::size_t i = 0; i < colours.size(); ++i) {
    colours[i] = {static_cast<std::uint8_t>(i % 256), static_cast<std::uint8_t>(i * 7 % 256), 9};
  }
  booth::core::GltfLevel level;
  level.name = "figure";
  level.mesh = &m;
  level.colours = &colours;
  EXPECT_EQ(booth::core::decode_glb_colours(booth::core::encode_glb(level, nullptr)), colours);
  EXPECT_TRUE(booth::core::decode_glb_colours(booth::core::encode_glb(m, "figure")).empty());
}

// A coloured mesh draws in its colours, lit as the clay is: the figure's left half (+x, the
// viewer's right in the front view) red, its right half blue.
TEST_F(Render, AColouredMeshDrawsInItsColours) {
  const TriMesh m = figure();
  booth::core::VertexColours colours(m.positions.size());
  for (std::size_t i = 0; i < colours.size(); ++i) {
    colours[i] =
        m.positions[i].x() > 0.0f ? booth::core::Rgb8{220, 30, 30} : booth::core::Rgb8{30, 30, 220};
  }
  booth::ui::RenderOptions o = small(View::kFront);
  o.colours = colours;
  const Image img = renderer().render(m, o);
  int red_right = 0, blue_left = 0, wrong = 0;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      if (is_background(img, x, y, o.background)) continue;
      const std::uint8_t* p = img.pixel(x, y);
      const bool red = p[0] > 2 * p[2], blue = p[2] > 2 * p[0];
      if (x > img.width / 2 + 2) {
        red_right += red ? 1 : 0;
        wrong += blue ? 1 : 0;
      } else if (x < img.width / 2 - 2) {
        blue_left += blue ? 1 : 0;
        wrong += red ? 1 : 0;
      }
    }
  }
  EXPECT_GT(red_right, 200);
  EXPECT_GT(blue_left, 200);
  EXPECT_EQ(wrong, 0);
  o.colours = std::span<const booth::core::Rgb8>(colours.data(), 3);
  EXPECT_THROW((void)renderer().render(m, o), std::invalid_argument);
}

// A real set on disk (booth lod's files), thumbnails added: listed in the manifest, verified and
// copied into a library with the set.
TEST_F(Render, ThumbnailsGoIntoTheSetAndItsManifest) {
  TriMesh sphere = booth::test::icosphere(4);  // 5,120 faces
  booth::core::scale(sphere, 0.2f);
  booth::config::LodLadder ladder;
  ladder.name = "test";
  ladder.levels = {{"fine", std::nullopt, 0.0, std::nullopt},
                   {"medium", 1000, 40.0, std::nullopt},
                   {"rough", 200, 100.0, std::nullopt}};
  booth::core::LodParams params;
  params.error.samples = 2000;
  const booth::core::LodSet set = booth::core::build_lod_set(sphere, ladder, params);
  const fs::path tmp =
      fs::path(::testing::TempDir()) / ("booth-thumbnails-" + std::to_string(::getpid()));
  fs::remove_all(tmp);
  booth::core::LodSetInfo info;
  info.set_id = "thumbs-1";
  info.created_utc = "2026-01-01T00:00:00Z";
  info.ladder = ladder;
  const fs::path set_dir = tmp / "thumbs-1";
  (void)booth::core::write_lod_set(set_dir, set, info);

  booth::ui::ThumbnailOptions o;
  o.width = 60;
  o.height = 80;
  o.sheet.cell_width = 60;
  o.sheet.cell_height = 80;
  const booth::core::LodManifest m = booth::ui::write_set_thumbnails(renderer(), set_dir, o);
  booth::ui::SheetOptions titled = o.sheet;
  titled.title = "thumbs-1";  // the sheet's title is the set id
  for (const std::string name : {"sheet.png", "lod0.png", "lod1.png", "lod2.png"}) {
    const auto it = std::find_if(m.files.begin(), m.files.end(),
                                 [&](const booth::core::SetFile& f) { return f.path == name; });
    EXPECT_NE(it, m.files.end()) << name << " is not in the manifest";
    EXPECT_EQ(booth::ui::read_png(set_dir / name).height,
              name == "sheet.png" ? booth::ui::sheet_height(titled) : 80);
  }
  EXPECT_NO_THROW(booth::core::verify_set(set_dir, m));
  // Levels as the manifest says, meshes as the .glb files hold.
  const booth::ui::LoadedSet loaded = booth::ui::load_set(set_dir);
  ASSERT_EQ(loaded.meshes.size(), 3u);
  EXPECT_EQ(loaded.manifest_levels[1].name, "medium");
  EXPECT_EQ(loaded.meshes[1].faces.size(), set.levels[1].mesh.faces.size());
  EXPECT_DOUBLE_EQ(loaded.manifest_levels[2].rms_m, set.levels[2].error.rms_m);
  EXPECT_DOUBLE_EQ(loaded.manifest_levels[2].switch_distance_m, 100.0);
  // Again: replaced, not listed twice.
  const booth::core::LodManifest again = booth::ui::write_set_thumbnails(renderer(), set_dir, o);
  EXPECT_EQ(again.files.size(), m.files.size());
  // Into a library: the thumbnails travel with the set.
  (void)booth::core::add_set(tmp / "library", set_dir, "2026-01-01T00:00:00Z");
  EXPECT_TRUE(fs::exists(tmp / "library" / "thumbs-1" / "sheet.png"));
  EXPECT_TRUE(fs::exists(tmp / "library" / "thumbs-1" / "lod2.png"));
  fs::remove_all(tmp);
}

}  // namespace

namespace {

// A manifest the library accepts (read_manifest needs only faces) but a viewer cannot use: the
// viewer's reader names the missing field.
TEST(LoadSet, NamesWhatTheManifestLacks) {
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("booth-load-set-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  booth::storage::write_file_atomically(
      dir / "manifest.json",
      R"({"format": "booth-lod-set/1", "set_id": "s", "created_utc": "t", "template": null,
          "mask_preset": null, "levels": [{"faces": 4}], "files": []})");
  EXPECT_NO_THROW((void)booth::core::read_manifest(dir));
  try {
    (void)booth::ui::load_set(dir);
    ADD_FAILURE() << "no error";
  } catch (const booth::core::LodLibraryError& e) {
    EXPECT_NE(std::string(e.what()).find("levels[0].name: missing"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
