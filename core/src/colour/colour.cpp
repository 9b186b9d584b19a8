// SPDX-License-Identifier: Apache-2.0
#include "booth/core/colour.hpp"
#include "booth/core/texture.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

#include "booth/core/mesh_io.hpp"
#include "booth/core/surface_distance.hpp"

namespace booth::core {
namespace {

// sRGB's transfer function undone: a channel of 0..255 to linear light in [0, 1].
double linear(std::uint8_t v) {
  const double c = v / 255.0;
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

// CIELAB's compression of a ratio to the white point.
double lab_f(double t) {
  constexpr double kDelta = 6.0 / 29.0;
  return t > kDelta * kDelta * kDelta ? std::cbrt(t) : t / (3.0 * kDelta * kDelta) + 4.0 / 29.0;
}

std::uint8_t channel(double v) {
  return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
}

}  // namespace

std::vector<std::string> colour_property_names() {
  return {"red", "green", "blue"};
}

std::vector<VertexColumn> colour_columns(const VertexColours& colours) {
  const std::vector<std::string> names = colour_property_names();
  std::vector<VertexColumn> columns(3);
  for (std::size_t k = 0; k < 3; ++k) {
    columns[k].name = names[k];
    columns[k].type = VertexColumn::Type::kUInt8;
    columns[k].values.reserve(colours.size());
  }
  for (const Rgb8& c : colours) {
    columns[0].values.push_back(c.r);
    columns[1].values.push_back(c.g);
    columns[2].values.push_back(c.b);
  }
  return columns;
}

VertexColours colours_from_columns(std::span<const std::vector<double>> columns,
                                   std::size_t vertices) {
  VertexColours out(vertices);
  for (std::size_t v = 0; v < vertices; ++v) {
    out[v] = {channel(columns[0][v]), channel(columns[1][v]), channel(columns[2][v])};
  }
  return out;
}

VertexColours transfer_colours(const TriMesh& source, const VertexColours& colours,
                               const TriMesh& target) {
  VertexColours out;
  out.reserve(target.vertex_count());
  for (const SurfacePlace& place : surface_places(source, target)) {
    if (place.vertex) {
      out.push_back(colours[*place.vertex]);
      continue;
    }
    const Face& f = source.faces[place.face];
    out.push_back(interpolate(colours[f[0]], colours[f[1]], colours[f[2]], place.bary));
  }
  return out;
}

Rgb8 interpolate(Rgb8 a, Rgb8 b, Rgb8 c, const Vec3d& w) {
  return {channel(w[0] * a.r + w[1] * b.r + w[2] * c.r),
          channel(w[0] * a.g + w[1] * b.g + w[2] * c.g),
          channel(w[0] * a.b + w[1] * b.b + w[2] * c.b)};
}

Lab to_lab(Rgb8 c) {
  const double r = linear(c.r), g = linear(c.g), b = linear(c.b);
  // sRGB (IEC 61966-2-1) to XYZ, D65, then relative to the D65 white.
  const double x = (0.4124564 * r + 0.3575761 * g + 0.1804375 * b) / 0.95047;
  const double y = 0.2126729 * r + 0.7151522 * g + 0.0721750 * b;
  const double z = (0.0193339 * r + 0.1191920 * g + 0.9503041 * b) / 1.08883;
  const double fx = lab_f(x), fy = lab_f(y), fz = lab_f(z);
  return {116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)};
}

double delta_e76(Rgb8 x, Rgb8 y) {
  const Lab a = to_lab(x), b = to_lab(y);
  return std::sqrt((a.l - b.l) * (a.l - b.l) + (a.a - b.a) * (a.a - b.a) +
                   (a.b - b.b) * (a.b - b.b));
}

Rgb8 mix(Rgb8 a, Rgb8 b, double weight) {
  const double w = std::clamp(weight, 0.0, 1.0);
  return {channel(a.r + w * (b.r - a.r)), channel(a.g + w * (b.g - a.g)),
          channel(a.b + w * (b.b - a.b))};
}

ColouredMesh read_coloured_mesh(const std::filesystem::path& path) {
  ColouredMesh out;
  bool obj = false;
  try {
    obj = format_from_path(path) == MeshFormat::kObj;
  } catch (const MeshIoError&) {  // read_mesh below names the extension
  }
  if (obj) {
    std::optional<TexturedMesh> textured = read_textured_mesh(path);
    if (textured) {
      out.colours = vertex_colours(*textured);
      out.mesh = std::move(textured->mesh);
      return out;
    }
  }
  std::vector<std::vector<double>> columns;
  out.mesh = read_mesh_columns(path, colour_property_names(), columns, /*optional=*/true);
  if (columns.size() == 3) out.colours = colours_from_columns(columns, out.mesh.vertex_count());
  return out;
}

void write_coloured_mesh(const std::filesystem::path& path, const TriMesh& mesh,
                         const VertexColours& colours, bool binary) {
  if (colours.size() != mesh.vertex_count()) {
    throw std::invalid_argument(path.string() + ": " + std::to_string(colours.size()) +
                                " colours for " + std::to_string(mesh.vertex_count()) +
                                " vertices");
  }
  const std::vector<VertexColumn> columns = colour_columns(colours);
  WriteOptions w;
  w.binary = binary;
  w.columns = columns;
  write_mesh(path, mesh, w);
}

ColourError colour_error(const TriMesh& mesh, const VertexColours& colours, const TriMesh& truth,
                         const VertexColours& truth_colours) {
  if (colours.size() != mesh.positions.size() || truth_colours.size() != truth.positions.size()) {
    throw std::invalid_argument("colour_error: not one colour per vertex");
  }
  const VertexColours expected = transfer_colours(truth, truth_colours, mesh);
  std::vector<double> d(colours.size());
  double sum = 0.0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    d[i] = delta_e76(colours[i], expected[i]);
    sum += d[i];
  }
  ColourError e;
  e.vertices = d.size();
  if (d.empty()) return e;
  e.mean = sum / static_cast<double>(d.size());
  std::sort(d.begin(), d.end());
  e.median = d[d.size() / 2];
  e.p90 = d[std::min(d.size() - 1, d.size() * 9 / 10)];
  return e;
}

}  // namespace booth::core
