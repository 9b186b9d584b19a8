// SPDX-License-Identifier: Apache-2.0
#pragma once
// Per-vertex colour (issue 17): 8-bit sRGB per vertex, as PLY files carry it (vertex properties
// `red`, `green`, `blue`, uchar), and the CIELAB colour difference the booth's colour targets are
// stated in (dE76: the Euclidean distance in L*a*b*, D65 white).

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "booth/core/mesh.hpp"
#include "booth/core/mesh_io.hpp"

namespace booth::core {

struct Rgb8 {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb8&) const = default;
};
using VertexColours = std::vector<Rgb8>;  // one per vertex of a mesh, or empty: no colour

// CIE L*a*b* (D65) of an sRGB colour: L* in [0, 100], a* and b* about [-128, 128].
struct Lab {
  double l = 0.0, a = 0.0, b = 0.0;
};
[[nodiscard]] Lab to_lab(Rgb8 c);
// dE76 = |Lab(x) - Lab(y)|: about 2.3 is the smallest difference a person sees side by side.
[[nodiscard]] double delta_e76(Rgb8 x, Rgb8 y);

// The colour `weight` of the way from `a` to `b` (0: a, 1: b; clamped), each channel rounded.
[[nodiscard]] Rgb8 mix(Rgb8 a, Rgb8 b, double weight);

// The colour at barycentric weights w (summing to 1) between a face's corner colours a, b, c, each
// channel rounded: what a mesh's vertex colours show inside a face.
[[nodiscard]] Rgb8 interpolate(Rgb8 a, Rgb8 b, Rgb8 c, const Vec3d& w);

struct ColouredMesh {
  TriMesh mesh;
  VertexColours colours;  // empty when the file has none
};

// read_mesh, and the vertices' red, green and blue when the file is a PLY that has all three (any
// PLY scalar type; values rounded and clamped to 0..255), or a textured OBJ (texture.hpp: each
// vertex the mean of its corners' texture colours). Throws MeshIoError as read_mesh and
// read_textured_mesh do.
[[nodiscard]] ColouredMesh read_coloured_mesh(const std::filesystem::path& path);

// write_mesh with each vertex's red, green and blue (uchar) after x, y, z; PLY only. Throws
// std::invalid_argument when `colours` is not one per vertex, MeshIoError as write_mesh does
// (also for a path that is not .ply).
void write_coloured_mesh(const std::filesystem::path& path, const TriMesh& mesh,
                         const VertexColours& colours, bool binary = true);

// The colour's PLY vertex properties (red, green, blue as uchar), their names in that order, and
// the columns read back as colours (each value rounded and clamped to 0..255). Precondition of
// colours_from_columns: the 3 columns, `vertices` values each.
[[nodiscard]] std::vector<std::string> colour_property_names();
[[nodiscard]] std::vector<VertexColumn> colour_columns(const VertexColours& colours);
[[nodiscard]] VertexColours colours_from_columns(std::span<const std::vector<double>> columns,
                                                 std::size_t vertices);

// The colours of `target`, a changed copy of `source` (cleaned, simplified): each vertex takes
// the colour of the closest point of `source`, its own exactly where it is one of source's
// vertices, else interpolated over the closest triangle. Precondition: one colour per vertex of
// source, which has a face. O((V_target + F_source) log F_source).
[[nodiscard]] VertexColours transfer_colours(const TriMesh& source, const VertexColours& colours,
                                             const TriMesh& target);

// The colour error of a coloured mesh against a coloured truth (issue 17's target): dE76 at
// each vertex of `mesh` between its colour and the truth's at the closest point of `truth`
// (transfer_colours). Preconditions: one colour per vertex of each mesh; truth has a face.
struct ColourError {
  std::size_t vertices = 0;
  double median = 0.0;
  double p90 = 0.0;
  double mean = 0.0;
};
[[nodiscard]] ColourError colour_error(const TriMesh& mesh, const VertexColours& colours,
                                       const TriMesh& truth, const VertexColours& truth_colours);

}  // namespace booth::core
