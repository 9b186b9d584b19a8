// SPDX-License-Identifier: Apache-2.0
// The LOD levels' texture atlas and baked colour (core/texture_bake.hpp).

#include "booth/core/texture_bake.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "booth/core/colour.hpp"
#include "booth/core/gltf_writer.hpp"
#include "booth/core/jpeg.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/surface_distance.hpp"
#include "test_support.hpp"

namespace {

using booth::core::AtlasParams;
using booth::core::Rgb8;
using booth::core::TriMesh;
using booth::core::UvAtlas;
using booth::core::Vec2f;
using booth::core::Vec3d;
using booth::core::Vec3f;

AtlasParams params_of(int size, int gutter, double max_chart_angle_deg) {
  AtlasParams p;
  p.size = size;
  p.gutter = gutter;
  p.max_chart_angle_deg = max_chart_angle_deg;
  return p;
}

// A unit cube, outward faces, the two triangles of each side one after the other.
TriMesh cube_mesh() {
  TriMesh m;
  for (int i = 0; i < 8; ++i) m.positions.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  m.faces = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
             {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  return m;
}

// A pattern with edges sharper than a coarse mesh's vertices can carry: eight bands of latitude,
// red and blue in turn, and a green cap.
Rgb8 pattern(const Vec3d& p) {
  const Vec3d n = p.normalized();
  if (n.y() > 0.8) return {40, 200, 60};
  const int band = static_cast<int>(std::floor((n.y() + 1.0) * 4.0));
  return band % 2 == 0 ? Rgb8{220, 40, 40} : Rgb8{40, 60, 220};
}

std::vector<Rgb8> pattern_colours(const TriMesh& mesh) {
  std::vector<Rgb8> out;
  for (const Vec3f& p : mesh.positions) out.push_back(pattern(p.cast<double>()));
  return out;
}

double uv_cross(const Vec2f& a, const Vec2f& b, const Vec2f& c) {
  return static_cast<double>((b - a).x()) * (c - a).y() -
         static_cast<double>((b - a).y()) * (c - a).x();
}

// How many faces cover each texel's centre (strictly inside).
std::vector<int> coverage(const UvAtlas& atlas) {
  const int size = atlas.size;
  std::vector<int> count(static_cast<std::size_t>(size) * size, 0);
  for (const auto& uv : atlas.corner_uv) {
    std::array<Vec2f, 3> t;
    for (int k = 0; k < 3; ++k) t[k] = uv[k] * static_cast<float>(size);
    const double det = uv_cross(t[0], t[1], t[2]);
    if (std::abs(det) < 1e-12) continue;
    for (int y = 0; y < size; ++y) {
      for (int x = 0; x < size; ++x) {
        const Vec2f c(static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f);
        const double w0 = uv_cross(t[1], t[2], c) / det;
        const double w1 = uv_cross(t[2], t[0], c) / det;
        const double w2 = uv_cross(t[0], t[1], c) / det;
        if (w0 > 1e-6 && w1 > 1e-6 && w2 > 1e-6) ++count[static_cast<std::size_t>(y) * size + x];
      }
    }
  }
  return count;
}

TEST(TextureAtlas, ChartsAreOneToOneInsideTheTextureAndStretchLittle) {
  const TriMesh sphere = booth::test::icosphere(3);  // 1,280 faces
  const AtlasParams params = params_of(128, 2, 45.0);
  const UvAtlas atlas = booth::core::make_uv_atlas(sphere, params);
  ASSERT_EQ(atlas.corner_uv.size(), sphere.faces.size());
  ASSERT_EQ(atlas.chart.size(), sphere.faces.size());
  EXPECT_GT(atlas.charts, 5u);                       // a sphere is no plane
  EXPECT_LT(atlas.charts, sphere.faces.size() / 8);  // but charts are many faces
  EXPECT_GT(atlas.fill, 0.25);
  EXPECT_LE(atlas.fill, 1.0);
  const double min_cos = std::cos(params.max_chart_angle_deg * std::numbers::pi / 180.0);
  const double s2 = atlas.texels_per_m * atlas.texels_per_m;
  for (std::size_t f = 0; f < sphere.faces.size(); ++f) {
    for (const Vec2f& uv : atlas.corner_uv[f]) {
      EXPECT_GE(uv.minCoeff(), 0.0f);
      EXPECT_LE(uv.maxCoeff(), 1.0f);
    }
    // A chart's projection shrinks a face's area by the cosine of its normal to the chart's axis.
    const auto& uv = atlas.corner_uv[f];
    const double texel_area =
        0.5 * std::abs(uv_cross(uv[0], uv[1], uv[2])) * params.size * params.size;
    const double area = 0.5 * booth::core::face_cross(sphere, f).norm();
    EXPECT_LE(texel_area / (s2 * area), 1.0 + 1e-3) << "face " << f;
    EXPECT_GE(texel_area / (s2 * area), min_cos - 1e-3) << "face " << f;
  }
  const std::vector<int> count = coverage(atlas);
  EXPECT_LE(*std::max_element(count.begin(), count.end()), 1) << "two faces share a texel";
}

TEST(TextureAtlas, EachFaceOfACubeLiesInOneChart) {
  const TriMesh cube = cube_mesh();
  const UvAtlas atlas = booth::core::make_uv_atlas(cube, params_of(64, 2, 45.0));
  EXPECT_EQ(atlas.charts, 6u);
  for (std::size_t f = 0; f < cube.faces.size(); f += 2) {
    EXPECT_EQ(atlas.chart[f], atlas.chart[f + 1]) << "the two triangles of a side";
  }
}

TEST(TextureAtlas, RefusesParametersOutOfRangeNamingThem) {
  const TriMesh sphere = booth::test::icosphere(1);
  const auto message = [&](const AtlasParams& p) {
    try {
      (void)booth::core::make_uv_atlas(sphere, p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(params_of(8, 2, 45.0)).find("atlas size 8"), std::string::npos);
  EXPECT_NE(message(params_of(64, 0, 45.0)).find("atlas gutter 0"), std::string::npos);
  EXPECT_NE(message(params_of(64, 2, 90.0)).find("max_chart_angle_deg"), std::string::npos);
  EXPECT_NE(message(params_of(16, 2, 10.0)).find("do not fit"), std::string::npos);
  EXPECT_THROW((void)booth::core::make_uv_atlas(TriMesh{}, {}), std::invalid_argument);
}

// The fine mesh's colour at the point closest to p, between its face's corners.
Rgb8 fine_colour_at(const TriMesh& fine, const std::vector<Rgb8>& colours,
                    const booth::core::TriangleBvh& bvh, const Vec3d& p) {
  const booth::core::TriangleBvh::Hit hit = bvh.closest(p);
  const booth::core::Face& f = fine.faces[hit.face];
  const Vec3d a = fine.positions[f[0]].cast<double>(), b = fine.positions[f[1]].cast<double>(),
              c = fine.positions[f[2]].cast<double>();
  const double total = (b - a).cross(c - a).norm();
  const Vec3d w((b - hit.point).cross(c - hit.point).norm() / total,
                (c - hit.point).cross(a - hit.point).norm() / total,
                (a - hit.point).cross(b - hit.point).norm() / total);
  double rgb[3] = {0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    rgb[0] += w[k] * colours[f[k]].r;
    rgb[1] += w[k] * colours[f[k]].g;
    rgb[2] += w[k] * colours[f[k]].b;
  }
  const auto channel = [](double v) {
    return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
  };
  return {channel(rgb[0]), channel(rgb[1]), channel(rgb[2])};
}

// The colour error of a coarse sphere against the pattern: at the centre of each face, the
// texture's colour against the vertex colours' interpolation.
TEST(TextureBake, ACoarseLevelShowsTheFineColourItsVerticesCannotCarry) {
  const TriMesh fine = booth::test::icosphere(5);    // 20,480 faces
  const TriMesh coarse = booth::test::icosphere(2);  // 320 faces
  const std::vector<Rgb8> fine_colours = pattern_colours(fine);
  const booth::core::TriangleBvh bvh(fine);
  const UvAtlas atlas = booth::core::make_uv_atlas(coarse, params_of(256, 2, 45.0));
  const booth::core::Texture texture =
      booth::core::bake_colour_texture(coarse, atlas, fine, bvh, fine_colours);
  ASSERT_EQ(texture.width, 256);
  ASSERT_EQ(texture.rgb.size(), 256u * 256u * 3u);
  const std::vector<Rgb8> coarse_colours = pattern_colours(coarse);
  std::vector<double> textured, per_vertex;
  for (std::size_t f = 0; f < coarse.faces.size(); ++f) {
    // Points inside the face, away from its edges (where the true pattern is sampled on the fine
    // sphere's surface closest to them, as the bake does).
    for (const Vec3d& w : {Vec3d(1.0 / 3, 1.0 / 3, 1.0 / 3), Vec3d(0.6, 0.2, 0.2),
                           Vec3d(0.2, 0.6, 0.2), Vec3d(0.2, 0.2, 0.6)}) {
      Vec3d p = Vec3d::Zero();
      Vec2f uv = Vec2f::Zero();
      double rgb[3] = {0, 0, 0};
      for (int k = 0; k < 3; ++k) {
        p += w[k] * coarse.positions[coarse.faces[f][k]].cast<double>();
        uv += static_cast<float>(w[k]) * atlas.corner_uv[f][k];
        const Rgb8 c = coarse_colours[coarse.faces[f][k]];
        rgb[0] += w[k] * c.r;
        rgb[1] += w[k] * c.g;
        rgb[2] += w[k] * c.b;
      }
      const Rgb8 truth = fine_colour_at(fine, fine_colours, bvh, p);
      textured.push_back(
          booth::core::delta_e76(booth::core::sample_gltf_texture(texture, uv), truth));
      const Rgb8 interpolated{static_cast<std::uint8_t>(std::lround(rgb[0])),
                              static_cast<std::uint8_t>(std::lround(rgb[1])),
                              static_cast<std::uint8_t>(std::lround(rgb[2]))};
      per_vertex.push_back(booth::core::delta_e76(interpolated, truth));
    }
  }
  std::sort(textured.begin(), textured.end());
  std::sort(per_vertex.begin(), per_vertex.end());
  const auto p90 = [](const std::vector<double>& v) { return v[v.size() * 9 / 10]; };
  EXPECT_LT(textured[textured.size() / 2], 2.0);
  EXPECT_LT(p90(textured), 0.25 * p90(per_vertex))
      << "textured p90 " << p90(textured) << ", per vertex " << p90(per_vertex);
}

TEST(TextureBake, TheGutterRepeatsTheChartAndTheRestIsTheMeanColour) {
  const TriMesh cube = cube_mesh();
  std::vector<Rgb8> colours(cube.positions.size(), Rgb8{200, 100, 50});
  const booth::core::TriangleBvh bvh(cube);
  const UvAtlas atlas = booth::core::make_uv_atlas(cube, params_of(64, 2, 45.0));
  const booth::core::Texture texture =
      booth::core::bake_colour_texture(cube, atlas, cube, bvh, colours);
  for (std::size_t i = 0; i < texture.rgb.size(); i += 3) {
    ASSERT_EQ(texture.rgb[i], 200);
    ASSERT_EQ(texture.rgb[i + 1], 100);
    ASSERT_EQ(texture.rgb[i + 2], 50);
  }
  colours.pop_back();
  EXPECT_THROW((void)booth::core::bake_colour_texture(cube, atlas, cube, bvh, colours),
               std::invalid_argument);
}

// Where the colour varies the atlas spends more texels: a sphere grey below its equator and
// banded above gets at least twice the texel area per square metre above.
TEST(TextureAtlas, ColourDetailGetsTheTexels) {
  const TriMesh fine = booth::test::icosphere(5);
  const TriMesh coarse = booth::test::icosphere(3);
  std::vector<Rgb8> colours = pattern_colours(fine);
  for (std::size_t v = 0; v < fine.positions.size(); ++v) {
    if (fine.positions[v].y() < 0.0f) colours[v] = Rgb8{128, 128, 128};
  }
  const booth::core::TriangleBvh bvh(fine);
  const std::vector<float> weights = booth::core::colour_detail_weights(coarse, fine, bvh, colours);
  AtlasParams params = params_of(256, 2, 45.0);
  params.face_weight = weights;
  const UvAtlas atlas = booth::core::make_uv_atlas(coarse, params);
  double below = 0.0, below_area = 0.0, above = 0.0, above_area = 0.0;
  for (std::size_t f = 0; f < coarse.faces.size(); ++f) {
    const auto& uv = atlas.corner_uv[f];
    const double texels = 0.5 * std::abs(uv_cross(uv[0], uv[1], uv[2]));
    const double area = 0.5 * booth::core::face_cross(coarse, f).norm();
    const float y =
        (coarse.positions[coarse.faces[f][0]].y() + coarse.positions[coarse.faces[f][1]].y() +
         coarse.positions[coarse.faces[f][2]].y()) /
        3.0f;
    if (y < -0.3f) {
      below += texels;
      below_area += area;
    } else if (y > 0.3f) {
      above += texels;
      above_area += area;
    }
  }
  EXPECT_GT((above / above_area) / (below / below_area), 2.0);
  std::vector<float> bad(coarse.faces.size(), 0.0f);
  params.face_weight = bad;
  EXPECT_THROW((void)booth::core::make_uv_atlas(coarse, params), std::invalid_argument);
}

// A textured level written and read back: the same mesh (its vertices' copies one again) and
// colours from its texture close to the ones baked into it.
TEST(TextureBake, ATexturedLevelReadsBackAsItsMeshWithItsColours) {
  const TriMesh fine = booth::test::icosphere(4);
  const TriMesh coarse = booth::test::icosphere(2);
  const std::vector<Rgb8> fine_colours = pattern_colours(fine);
  const booth::core::TriangleBvh bvh(fine);
  const UvAtlas atlas = booth::core::make_uv_atlas(coarse, params_of(256, 2, 45.0));
  const booth::core::Texture texture =
      booth::core::bake_colour_texture(coarse, atlas, fine, bvh, fine_colours);
  const std::vector<std::uint8_t> jpeg =
      booth::core::encode_jpeg(texture.rgb, texture.width, texture.height);
  booth::core::GltfLevel level{"ball", &coarse};
  level.atlas = &atlas;
  level.base_colour_jpeg = &jpeg;
  const std::string glb = booth::core::encode_glb(level, nullptr);

  const TriMesh back = booth::core::decode_glb(glb);
  ASSERT_EQ(back.positions.size(), coarse.positions.size());
  EXPECT_EQ(back.positions, coarse.positions);
  EXPECT_EQ(back.faces, coarse.faces);
  const booth::core::VertexColours colours = booth::core::decode_glb_colours(glb);
  ASSERT_EQ(colours.size(), coarse.positions.size());
  std::vector<double> error;
  for (std::size_t v = 0; v < colours.size(); ++v) {
    error.push_back(booth::core::delta_e76(
        colours[v], fine_colour_at(fine, fine_colours, bvh, coarse.positions[v].cast<double>())));
  }
  std::sort(error.begin(), error.end());
  // JPEG halves the chroma of the saturated bands; a grey read-back would be about 50 off.
  EXPECT_LT(error[error.size() / 2], 6.0);

  // An atlas without its image, or one for another mesh, is refused.
  booth::core::GltfLevel half{"ball", &coarse};
  half.atlas = &atlas;
  EXPECT_THROW((void)booth::core::encode_glb(half, nullptr), std::invalid_argument);
  const TriMesh other = booth::test::icosphere(1);
  booth::core::GltfLevel wrong{"ball", &other};
  wrong.atlas = &atlas;
  wrong.base_colour_jpeg = &jpeg;
  EXPECT_THROW((void)booth::core::encode_glb(wrong, nullptr), std::invalid_argument);
}

// A corrupt texture in a file is a clear error, not grey colours.
TEST(TextureBake, ACorruptTextureIsAnErrorNamingIt) {
  const TriMesh coarse = booth::test::icosphere(1);
  const UvAtlas atlas = booth::core::make_uv_atlas(coarse, params_of(64, 2, 45.0));
  std::vector<std::uint8_t> jpeg =
      booth::core::encode_jpeg(std::vector<std::uint8_t>(64 * 64 * 3, 128), 64, 64);
  for (std::size_t i = jpeg.size() / 2; i + 2 < jpeg.size(); ++i) jpeg[i] = 0x5a;
  booth::core::GltfLevel level{"ball", &coarse};
  level.atlas = &atlas;
  level.base_colour_jpeg = &jpeg;
  const std::string glb = booth::core::encode_glb(level, nullptr);
  EXPECT_EQ(booth::core::decode_glb(glb).positions.size(), coarse.positions.size());
  try {
    (void)booth::core::decode_glb_colours(glb);
    ADD_FAILURE() << "no error";
  } catch (const booth::core::MeshIoError& e) {
    EXPECT_NE(std::string(e.what()).find("base colour texture"), std::string::npos) << e.what();
  }
}

// A .glb with its JSON changed by `edit` (the chunks' lengths and padding made again).
std::string edited_glb(const std::string& glb, const std::function<void(nlohmann::json&)>& edit) {
  std::uint32_t json_length = 0;
  std::memcpy(&json_length, glb.data() + 12, 4);
  nlohmann::json j = nlohmann::json::parse(glb.substr(20, json_length));
  edit(j);
  std::string text = j.dump();
  while (text.size() % 4 != 0) text += ' ';
  const std::string binary = glb.substr(20 + json_length);  // the BIN chunk, header and all
  const auto u32 = [](std::uint32_t v) {
    return std::string(reinterpret_cast<const char*>(&v), 4);
  };
  const auto total = static_cast<std::uint32_t>(12 + 8 + text.size() + binary.size());
  return glb.substr(0, 8) + u32(total) + u32(static_cast<std::uint32_t>(text.size())) +
         glb.substr(16, 4) + text + binary;
}

// A hostile file's offsets and lengths (a stick's set is read back for the contact sheet) are
// errors naming the reason, never reads past the buffer.
TEST(TextureBake, AHostileFilesOffsetsAreErrorsNotReadsPastTheBuffer) {
  const TriMesh coarse = booth::test::icosphere(1);
  const UvAtlas atlas = booth::core::make_uv_atlas(coarse, params_of(64, 2, 45.0));
  const std::vector<std::uint8_t> jpeg =
      booth::core::encode_jpeg(std::vector<std::uint8_t>(64 * 64 * 3, 128), 64, 64);
  booth::core::GltfLevel level{"ball", &coarse};
  level.atlas = &atlas;
  level.base_colour_jpeg = &jpeg;
  const std::string glb = booth::core::encode_glb(level, nullptr);
  const auto message = [](const std::string& bytes, bool colours) {
    try {
      if (colours) {
        (void)booth::core::decode_glb_colours(bytes);
      } else {
        (void)booth::core::decode_glb(bytes);
      }
    } catch (const booth::core::MeshIoError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // The image's view 4 GB long, or starting 4 GB in.
  for (const auto& change :
       {std::pair{"byteLength", 4000000000ULL}, std::pair{"byteOffset", 4000000000ULL}}) {
    const std::string bad = edited_glb(glb, [&](nlohmann::json& j) {
      nlohmann::json view = {{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 16}};
      view[change.first] = change.second;
      j["bufferViews"].push_back(view);
      j["images"][0]["bufferView"] = j["bufferViews"].size() - 1;
    });
    EXPECT_NE(message(bad, true).find("runs past its buffer"), std::string::npos)
        << change.first << ": " << message(bad, true);
  }
  // An accessor's view whose offset wraps a 64-bit sum.
  const std::string wrapped = edited_glb(
      glb, [](nlohmann::json& j) { j["bufferViews"][0]["byteOffset"] = 18446744073709551612ULL; });
  EXPECT_NE(message(wrapped, false).find("runs past its buffer"), std::string::npos)
      << message(wrapped, false);
}

// Degenerate inputs finish: a long sliver, a face of zero area; charts that cannot each have two
// texels are refused, not baked black.
TEST(TextureAtlas, SliversFinishAndTooManyChartsAreRefused) {
  TriMesh sliver;
  sliver.positions = {Vec3f(0, 0, 0), Vec3f(1e-7f, 0, 0), Vec3f(1, 1, 0)};
  sliver.faces = {{0, 1, 2}, {0, 0, 2}};
  EXPECT_EQ(booth::core::make_uv_atlas(sliver, params_of(64, 2, 45.0)).corner_uv.size(), 2u);
  TriMesh soup;  // separate triangles: a chart each
  for (std::uint32_t i = 0; i < 12; ++i) {
    const auto x = static_cast<float>(i);
    soup.positions.insert(soup.positions.end(),
                          {Vec3f(x, 0, 0), Vec3f(x + 0.5f, 0, 0), Vec3f(x, 0.5f, 0)});
    soup.faces.push_back({3 * i, 3 * i + 1, 3 * i + 2});
  }
  EXPECT_THROW((void)booth::core::make_uv_atlas(soup, params_of(16, 2, 45.0)),
               std::invalid_argument);
  soup.faces.resize(9);
  const UvAtlas atlas = booth::core::make_uv_atlas(soup, params_of(16, 2, 45.0));
  const std::vector<Rgb8> colours(soup.positions.size(), Rgb8{10, 200, 30});
  const booth::core::TriangleBvh bvh(soup);
  const booth::core::Texture texture =
      booth::core::bake_colour_texture(soup, atlas, soup, bvh, colours);
  for (std::size_t i = 0; i < texture.rgb.size(); i += 3) {
    ASSERT_EQ(texture.rgb[i + 1], 200) << "texel " << i / 3;
  }
  TriMesh nan = soup;
  nan.positions[0].x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW((void)booth::core::make_uv_atlas(nan, params_of(64, 2, 45.0)),
               std::invalid_argument);
}

}  // namespace
