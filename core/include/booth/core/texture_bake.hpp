// SPDX-License-Identifier: Apache-2.0
#pragma once
// A LOD level's colour texture (issue 17): a texture atlas for the level's own faces, and the
// colour of a finer coloured mesh baked into it, so that a coarse level shows the colour of the
// finest (the face's eyes and lips on 1,200 faces) instead of what its few vertices carry.
//
// The atlas is made of planar charts (docs/decisions.md, "The LOD levels' textures", says why): a
// chart grows from its largest face across edges to neighbours whose normals lie within
// max_chart_angle_deg of the seed's, each projected orthographically onto the seed's tangent plane,
// a face taken only where its projection overlaps none already in the chart and lies within 9 % of
// the mesh's diagonal of the seed (or three times the seed's size, if larger); so every chart is
// one-to-one and stretches no direction by more than 1 / cos(max_chart_angle_deg). The faces of
// charts of fewer than six faces then join a neighbouring chart within 20 degrees more, where they
// overlap nothing (those faces stretch up to 1 / cos(max_chart_angle_deg + 20)). The charts, turned
// to their smallest bounding boxes, are packed in shelves at one texel density for the whole level
// (the largest that fits), `gutter` texels apart.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "booth/core/colour.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/surface_distance.hpp"
#include "booth/core/texture.hpp"

namespace booth::core {

struct AtlasParams {
  int size = 512;                     // texels a side of the square texture; 16 to 8192
  int gutter = 2;                     // texels between charts and at the edges; 1 to size / 8
  double max_chart_angle_deg = 45.0;  // a chart's faces' normals from its seed's; (0, 80]
  bool grow_to_fit = false;  // charts that do not fit `size`: double it (up to 8192), not throw
  // Per face, the relative texel density it asks for, in [0.01, 100] (colour_detail_weights);
  // each chart is scaled by its faces' area-weighted mean. Empty: one density everywhere.
  std::span<const float> face_weight;
};

struct UvAtlas {
  int size = 0;
  int gutter = 0;
  // One per corner of each face, in glTF's convention: u to the right, v down from the image's
  // top row, texel (i, j) covering [i, i + 1) / size x [j, j + 1) / size.
  std::vector<std::array<Vec2f, 3>> corner_uv;
  std::vector<std::uint32_t> chart;  // of each face
  std::size_t charts = 0;
  double texels_per_m = 0.0;  // the texel density along the charts' planes, at face weight 1
  double fill = 0.0;          // share of the texture's texels inside a face
};

// The atlas of `mesh`. Faces of zero area get a chart of their own. Throws std::invalid_argument
// naming the parameter for parameters out of their ranges, for a mesh without faces, with a face
// naming a vertex it does not have or a vertex that is not finite, and for charts (each at least
// two texels a side and its gutter) that do not fit the texture.
[[nodiscard]] UvAtlas make_uv_atlas(const TriMesh& mesh, const AtlasParams& params = {});

// The texture of `mesh` through `atlas` (made for it): each texel inside a face takes the colour
// of `source` (whose hierarchy is source_bvh, one colour a vertex in source_colours) at the point
// of source closest to the texel's point on mesh, interpolated between the corners of source's
// face; the texels around each chart, out to the gutter, repeat the chart's edge (so that
// bilinear filtering and the first mipmap do not reach another chart; coarser mipmaps and JPEG's
// 16-texel blocks still mix neighbours a little); the rest is the mean colour (the source's when
// no face covers a texel). Rows from the top, as glTF's images. Throws std::invalid_argument when
// the atlas or the colours do not fit.
[[nodiscard]] Texture bake_colour_texture(const TriMesh& mesh, const UvAtlas& atlas,
                                          const TriMesh& source, const TriangleBvh& source_bvh,
                                          std::span<const Rgb8> source_colours);

// Per face of `mesh`, the texel density its colour asks for (AtlasParams::face_weight): from the
// largest colour difference (dE76) between the source's colour at the face's centre and at its
// corners, sqrt(dE / 4) within [0.25, 2]: a face of one colour (a body in its skin tone) takes a
// quarter of the density, the eyes and lips twice. Throws std::invalid_argument as
// bake_colour_texture does.
[[nodiscard]] std::vector<float> colour_detail_weights(const TriMesh& mesh, const TriMesh& source,
                                                       const TriangleBvh& source_bvh,
                                                       std::span<const Rgb8> source_colours);

// The colour of `texture` (rows from the top) at glTF texture coordinate uv, bilinear, repeating
// outside [0, 1] (glTF's default sampler). Precondition: !texture.empty().
[[nodiscard]] Rgb8 sample_gltf_texture(const Texture& texture, const Vec2f& uv);

}  // namespace booth::core
