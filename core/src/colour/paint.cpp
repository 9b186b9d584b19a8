// SPDX-License-Identifier: Apache-2.0
#include "booth/core/paint.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace booth::core {
namespace {

// Blend width of a region's edge, in head heights (a millimetre on an adult head).
constexpr double kEdge = 0.005;

// 0 outside, 1 inside, smooth across the edge: `inside` is a signed distance, positive inside.
double smooth_inside(double inside) {
  const double t = std::clamp(0.5 + inside / kEdge, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// Inside the ellipse of radii (rx, ry) about (cx, cy), as a signed distance in head heights
// (approximate: the normalised radius's excess times the smaller radius).
double ellipse_inside(double x, double y, double cx, double cy, double rx, double ry) {
  const double r = std::hypot((x - cx) / rx, (y - cy) / ry);
  return (1.0 - r) * std::min(rx, ry);
}

// A deterministic mottle in [-1, 1] at about `cell` head heights: value noise on a lattice.
double lattice(std::int64_t i, std::int64_t j, std::int64_t k) {
  std::uint64_t h = static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ULL ^
                    static_cast<std::uint64_t>(j) * 0xC2B2AE3D27D4EB4FULL ^
                    static_cast<std::uint64_t>(k) * 0x165667B19E3779F9ULL;
  h ^= h >> 31;
  h *= 0xBF58476D1CE4E5B9ULL;
  h ^= h >> 29;
  return static_cast<double>(h >> 11) / static_cast<double>(1ULL << 53) * 2.0 - 1.0;
}
double mottle(const Vec3d& q, double cell) {
  const Vec3d s = q / cell;
  const Vec3d f = s.array().floor();
  const Vec3d t = s - f;
  const auto i = static_cast<std::int64_t>(f.x()), j = static_cast<std::int64_t>(f.y()),
             k = static_cast<std::int64_t>(f.z());
  double sum = 0.0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    const double w = (dx ? t.x() : 1 - t.x()) * (dy ? t.y() : 1 - t.y()) * (dz ? t.z() : 1 - t.z());
    sum += w * lattice(i + dx, j + dy, k + dz);
  }
  return sum;
}

Rgb8 shade(Rgb8 c, double amount) {  // amount in about [-1, 1]: darker or lighter
  return amount < 0.0 ? mix(c, Rgb8{0, 0, 0}, -amount) : mix(c, Rgb8{255, 255, 255}, amount);
}

// The regions' weights at head coordinates q, each in [0, 1], in PaintRegion's order.
std::array<double, 7> region_weights(const Vec3d& q) {
  std::array<double, 7> w{};
  const double x = q.x(), y = q.y(), z = q.z();
  const double ax = std::abs(x);
  const bool face = z > -0.22;  // the front of the head, where the eyes, brows and lips are
  // Hair above a hairline falling from 0.80 at the forehead to 0.35 at the back; the ears (the
  // masks preset's ellipsoids) stay skin.
  const double back = std::clamp((-z - 0.15) / 0.45, 0.0, 1.0);
  const double hairline = 0.80 - 0.45 * back;
  const Vec3d ear((ax - 0.36) / 0.1, (y - 0.4) / 0.15, (z + 0.5) / 0.12);
  const double not_ear = smooth_inside((ear.norm() - 1.0) * 0.1);
  w[1] = smooth_inside(y - hairline) * not_ear;
  if (face) {
    w[2] = smooth_inside(std::min({y - 0.488, 0.515 - y, ax - 0.05, 0.22 - ax}));
    w[3] = smooth_inside(ellipse_inside(x, y, 0.0, 0.165, 0.085, 0.028));
    const double ex = x < 0.0 ? -0.135 : 0.135;
    w[4] = smooth_inside(ellipse_inside(x, y, ex, 0.43, 0.062, 0.024));
    w[5] = smooth_inside(ellipse_inside(x, y, ex, 0.43, 0.026, 0.026));
    w[6] = smooth_inside(ellipse_inside(x, y, ex, 0.43, 0.011, 0.011));
  }
  return w;
}

}  // namespace

const std::vector<HeadPalette>& head_palettes() {
  static const std::vector<HeadPalette> kPalettes = {
      {"light",
       {226, 180, 150},
       {214, 140, 130},
       {92, 62, 40},
       {70, 48, 32},
       {176, 92, 96},
       {236, 232, 226},
       {72, 112, 150},
       {18, 18, 20}},
      {"medium",
       {196, 140, 98},
       {186, 110, 88},
       {38, 28, 24},
       {30, 22, 20},
       {150, 78, 72},
       {232, 226, 216},
       {92, 64, 40},
       {16, 14, 14}},
      {"dark",
       {120, 78, 52},
       {116, 64, 48},
       {22, 18, 18},
       {18, 14, 14},
       {98, 52, 48},
       {226, 218, 206},
       {52, 34, 24},
       {12, 10, 10}},
  };
  return kPalettes;
}

const HeadPalette& head_palette(std::string_view name) {
  std::string choices;
  for (const HeadPalette& p : head_palettes()) {
    if (p.name == name) return p;
    choices += (choices.empty() ? "" : ", ") + p.name;
  }
  throw std::invalid_argument("no palette \"" + std::string(name) + "\" (the choices: " + choices +
                              ")");
}

std::string_view to_string(PaintRegion r) {
  constexpr std::string_view kNames[] = {"skin",   "hair", "brows", "lips",
                                         "sclera", "iris", "pupil"};
  return kNames[static_cast<int>(r)];
}

PaintedHead paint_head(const TriMesh& mesh, const HeadFrame& frame, const HeadPalette& palette) {
  PaintedHead out;
  out.colours.reserve(mesh.vertex_count());
  out.regions.reserve(mesh.vertex_count());
  for (const Vec3f& p : mesh.positions) {
    const Vec3d q = to_head_coordinates(frame, p.cast<double>());
    const std::array<double, 7> w = region_weights(q);
    // Skin, its blush on the cheeks and its mottle, then each region over it in turn.
    const double cheek = std::exp(
        -(std::pow((std::abs(q.x()) - 0.2) / 0.08, 2) + std::pow((q.y() - 0.3) / 0.08, 2)));
    Rgb8 c = shade(mix(palette.skin, palette.blush, 0.6 * cheek), 0.05 * mottle(q, 0.01));
    const Rgb8 hair = shade(palette.hair, 0.12 * mottle(q * 3.0, 0.01));
    const Rgb8 layers[7] = {
        c, hair, palette.brows, palette.lips, palette.sclera, palette.iris, palette.pupil};
    PaintRegion region = PaintRegion::kSkin;
    double strongest = 0.5;
    for (int k = 1; k < 7; ++k) {
      c = mix(c, layers[k], w[static_cast<std::size_t>(k)]);
      if (w[static_cast<std::size_t>(k)] >= strongest) {
        strongest = w[static_cast<std::size_t>(k)];
        region = static_cast<PaintRegion>(k);
      }
    }
    out.colours.push_back(c);
    out.regions.push_back(region);
  }
  return out;
}

}  // namespace booth::core
