// SPDX-License-Identifier: Apache-2.0
// The avatar's colour (avatar_colour.hpp).

#include "avatar_colour.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace booth::core::avatar_parts {
namespace {

constexpr double kNeckBandM = 0.06;  // the skin tone's sample: this close to the neck loop
constexpr double kSeamBandM = 0.03;  // the blend across the seam: this close to it
constexpr int kSeamSmoothing = 12;   // Jacobi steps of the blend

double distance_to_points(const Vec3f& p, const std::vector<Vec3f>& points) {
  double best = std::numeric_limits<double>::infinity();
  for (const Vec3f& q : points) best = std::min(best, static_cast<double>((p - q).squaredNorm()));
  return std::sqrt(best);
}

std::vector<Vec3f> loop_points(const TriMesh& mesh, const BoundaryLoop& loop) {
  std::vector<Vec3f> out;
  out.reserve(loop.vertices.size());
  for (const std::uint32_t v : loop.vertices) out.push_back(mesh.positions[v]);
  return out;
}

std::uint8_t median(std::vector<std::uint8_t>& v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Averages each seam vertex's colour with its neighbours', kSeamSmoothing times.
void smooth_seam(const TriMesh& mesh, const std::vector<std::uint8_t>& seam,
                 VertexColours& colours) {
  std::vector<Eigen::Vector3d> c(colours.size());
  for (std::size_t i = 0; i < c.size(); ++i)
    c[i] = Eigen::Vector3d(colours[i].r, colours[i].g, colours[i].b);
  for (int step = 0; step < kSeamSmoothing; ++step) {
    std::vector<Eigen::Vector3d> sum(c.size(), Eigen::Vector3d::Zero());
    std::vector<int> count(c.size(), 0);
    for (const Face& f : mesh.faces) {
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t a = f[k];
        if (seam[a] == 0) continue;
        sum[a] += c[f[(k + 1) % 3]] + c[f[(k + 2) % 3]];
        count[a] += 2;
      }
    }
    for (std::size_t i = 0; i < c.size(); ++i) {
      if (count[i] > 0) c[i] = 0.5 * c[i] + 0.5 * sum[i] / count[i];
    }
  }
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (seam[i] == 0) continue;
    auto byte = [](double v) {
      return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    };
    colours[i] = {byte(c[i].x()), byte(c[i].y()), byte(c[i].z())};
  }
}

}  // namespace

Rgb8 neck_skin_tone(const PreparedHead& head) {
  const std::vector<Vec3f> neck = loop_points(head.mesh, head.neck);
  std::array<std::vector<std::uint8_t>, 3> channels;
  for (std::size_t i = 0; i < head.mesh.positions.size(); ++i) {
    if (distance_to_points(head.mesh.positions[i], neck) > kNeckBandM) continue;
    channels[0].push_back(head.colours[i].r);
    channels[1].push_back(head.colours[i].g);
    channels[2].push_back(head.colours[i].b);
  }
  if (channels[0].empty()) return {200, 170, 150};  // no neck to measure: a mid skin tone
  return {median(channels[0]), median(channels[1]), median(channels[2])};
}

VertexColours colour_avatar(const TriMesh& avatar, const PreparedHead& head, const TriMesh& body,
                            Rgb8 skin_tone) {
  // The aligned head and the body as one coloured surface.
  TriMesh surface = head.mesh;
  const std::vector<Vec3f> seam = loop_points(surface, head.neck);
  VertexColours colours = head.colours;
  const auto offset = static_cast<std::uint32_t>(surface.positions.size());
  surface.positions.insert(surface.positions.end(), body.positions.begin(), body.positions.end());
  for (const Face& f : body.faces)
    surface.faces.push_back({f[0] + offset, f[1] + offset, f[2] + offset});
  colours.resize(surface.positions.size(), skin_tone);
  VertexColours out = transfer_colours(surface, colours, avatar);
  std::vector<std::uint8_t> near_seam(avatar.positions.size(), 0);
  for (std::size_t i = 0; i < avatar.positions.size(); ++i) {
    near_seam[i] = distance_to_points(avatar.positions[i], seam) <= kSeamBandM ? 1 : 0;
  }
  smooth_seam(avatar, near_seam, out);
  return out;
}

}  // namespace booth::core::avatar_parts
