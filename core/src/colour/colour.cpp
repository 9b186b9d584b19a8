// SPDX-License-Identifier: Apache-2.0
#include "booth/core/colour.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "booth/core/mesh_io.hpp"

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

const std::string kChannels[3] = {"red", "green", "blue"};

}  // namespace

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
  std::vector<std::vector<double>> columns;
  out.mesh = read_mesh_columns(path, kChannels, columns, /*optional=*/true);
  if (columns.size() != 3) return out;
  out.colours.resize(out.mesh.vertex_count());
  for (std::size_t v = 0; v < out.colours.size(); ++v) {
    out.colours[v] = {channel(columns[0][v]), channel(columns[1][v]), channel(columns[2][v])};
  }
  return out;
}

void write_coloured_mesh(const std::filesystem::path& path, const TriMesh& mesh,
                         const VertexColours& colours, bool binary) {
  if (colours.size() != mesh.vertex_count()) {
    throw std::invalid_argument(path.string() + ": " + std::to_string(colours.size()) +
                                " colours for " + std::to_string(mesh.vertex_count()) +
                                " vertices");
  }
  std::vector<VertexColumn> columns(3);
  for (int k = 0; k < 3; ++k) {
    columns[k].name = kChannels[k];
    columns[k].type = VertexColumn::Type::kUInt8;
    columns[k].values.reserve(colours.size());
  }
  for (const Rgb8& c : colours) {
    columns[0].values.push_back(c.r);
    columns[1].values.push_back(c.g);
    columns[2].values.push_back(c.b);
  }
  WriteOptions w;
  w.binary = binary;
  w.columns = columns;
  write_mesh(path, mesh, w);
}

}  // namespace booth::core
