// SPDX-License-Identifier: Apache-2.0
#include "booth/core/surface_distance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <utility>

namespace booth::core {
namespace {

constexpr std::uint32_t kLeafSize = 4;

// splitmix64 (Steele, Lea, Flood 2014): tiny, fast, and the same numbers everywhere, which
// std::uniform_real_distribution does not promise across standard libraries.
class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double uniform() {  // [0, 1), 53 random bits
    return static_cast<double>(next() >> 11) * 0x1.0p-53;
  }

 private:
  std::uint64_t state_;
};

Vec3d position(const TriMesh& mesh, std::uint32_t v) {
  return mesh.positions[v].cast<double>();
}

double box_distance_squared(const Vec3d& p, const Vec3d& lo, const Vec3d& hi) {
  const Vec3d d = (lo - p).cwiseMax(Vec3d::Zero()).cwiseMax(p - hi);
  return d.squaredNorm();
}

Vec3d closest_on_segment(const Vec3d& p, const Vec3d& a, const Vec3d& b) {
  const Vec3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 <= 0.0) return a;
  const double t = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
  return a + t * ab;
}

}  // namespace

Vec3d barycentric(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d e0 = b - a;
  const Vec3d e1 = c - a;
  const Vec3d d = p - a;
  const double d00 = e0.dot(e0), d01 = e0.dot(e1), d11 = e1.dot(e1);
  const double d20 = d.dot(e0), d21 = d.dot(e1);
  const double denom = d00 * d11 - d01 * d01;
  if (!(denom > 0.0)) return {1.0, 0.0, 0.0};  // degenerate: the first corner
  double v = (d11 * d20 - d01 * d21) / denom;
  double w = (d00 * d21 - d01 * d20) / denom;
  v = std::clamp(v, 0.0, 1.0);
  w = std::clamp(w, 0.0, 1.0 - v);
  return {1.0 - v - w, v, w};
}

Vec3d closest_point_on_triangle(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d ab = b - a;
  const Vec3d ac = c - a;
  const Vec3d ap = p - a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;

  const Vec3d bp = p - b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;

  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;

  const Vec3d cp = p - c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;

  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;

  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }

  const double sum = va + vb + vc;
  if (!(sum > 0.0)) {
    // Degenerate (collinear) triangle: the barycentric solve has no answer; its edges do.
    Vec3d best = closest_on_segment(p, a, b);
    for (const Vec3d& q : {closest_on_segment(p, b, c), closest_on_segment(p, c, a)}) {
      if ((q - p).squaredNorm() < (best - p).squaredNorm()) best = q;
    }
    return best;
  }
  return a + ab * (vb / sum) + ac * (vc / sum);
}

TriangleBvh::TriangleBvh(const TriMesh& mesh) {
  if (mesh.faces.empty()) throw std::invalid_argument("surface distance: the mesh has no faces");
  const std::size_t n = mesh.faces.size();
  std::vector<Vec3d> centroids(n);
  std::vector<std::uint32_t> order(n);
  for (std::size_t f = 0; f < n; ++f) {
    const Face& face = mesh.faces[f];
    centroids[f] =
        (position(mesh, face[0]) + position(mesh, face[1]) + position(mesh, face[2])) / 3.0;
    order[f] = static_cast<std::uint32_t>(f);
  }
  nodes_.reserve(2 * (n / kLeafSize + 1));
  build(mesh, 0, static_cast<std::uint32_t>(n), centroids, order);
  // The triangles in leaf order, once (build only permutes `order`), straight from the mesh: a
  // 700k-face mesh's tree is built without a second copy of its triangles.
  triangles_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Face& face = mesh.faces[order[i]];
    triangles_[i] = {mesh.positions[face[0]], mesh.positions[face[1]], mesh.positions[face[2]]};
  }
  face_ids_ = std::move(order);
}

// Median split on the longest axis of the centroids' box: balanced, so the depth is log2(F / 4)
// and the recursion is shallow whatever the mesh. `order` holds the faces of the subtree in
// [first, first + count); the split partitions that range in place (the same partition as
// sorting copies of the triangles at every node, without the copies).
std::uint32_t TriangleBvh::build(const TriMesh& mesh, std::uint32_t first, std::uint32_t count,
                                 const std::vector<Vec3d>& centroids,
                                 std::vector<std::uint32_t>& order) {
  const auto index = static_cast<std::uint32_t>(nodes_.size());
  nodes_.emplace_back();
  Vec3d lo = Vec3d::Constant(std::numeric_limits<double>::infinity());
  Vec3d hi = -lo;
  Vec3d clo = lo;
  Vec3d chi = hi;
  for (std::uint32_t i = first; i < first + count; ++i) {
    for (const std::uint32_t v : mesh.faces[order[i]]) {
      lo = lo.cwiseMin(position(mesh, v));
      hi = hi.cwiseMax(position(mesh, v));
    }
    clo = clo.cwiseMin(centroids[order[i]]);
    chi = chi.cwiseMax(centroids[order[i]]);
  }
  nodes_[index].lo = lo;
  nodes_[index].hi = hi;
  if (count <= kLeafSize) {
    nodes_[index].first = first;
    nodes_[index].count = count;
    return index;
  }
  int axis = 0;
  (chi - clo).maxCoeff(&axis);
  const std::uint32_t half = count / 2;
  const auto begin = order.begin() + first;
  std::nth_element(begin, begin + half, begin + count, [&](std::uint32_t x, std::uint32_t y) {
    return centroids[x][axis] < centroids[y][axis];
  });
  build(mesh, first, half, centroids, order);
  const std::uint32_t right = build(mesh, first + half, count - half, centroids, order);
  nodes_[index].first = right;
  nodes_[index].count = 0;
  return index;
}

TriangleBvh::Hit TriangleBvh::closest(const Vec3d& p) const {
  Hit best;
  best.distance_squared = std::numeric_limits<double>::infinity();
  // Depth is below 64 for any mesh that fits in memory (balanced tree of 2^32 faces: 31 levels).
  std::array<std::pair<std::uint32_t, double>, 64> stack;
  std::size_t top = 0;
  stack[top++] = {0, box_distance_squared(p, nodes_[0].lo, nodes_[0].hi)};
  while (top > 0) {
    const auto [index, box_d2] = stack[--top];
    if (box_d2 >= best.distance_squared) continue;
    const Node& node = nodes_[index];
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        const auto& t = triangles_[i];
        const Vec3d q = closest_point_on_triangle(p, t[0].cast<double>(), t[1].cast<double>(),
                                                  t[2].cast<double>());
        const double d2 = (q - p).squaredNorm();
        if (d2 < best.distance_squared) best = Hit{q, d2, face_ids_[i]};
      }
      continue;
    }
    const std::uint32_t left = index + 1;
    const std::uint32_t right = node.first;
    const double dl = box_distance_squared(p, nodes_[left].lo, nodes_[left].hi);
    const double dr = box_distance_squared(p, nodes_[right].lo, nodes_[right].hi);
    // Push the farther child first so that the nearer one is searched first.
    if (dl <= dr) {
      if (dr < best.distance_squared) stack[top++] = {right, dr};
      if (dl < best.distance_squared) stack[top++] = {left, dl};
    } else {
      if (dl < best.distance_squared) stack[top++] = {left, dl};
      if (dr < best.distance_squared) stack[top++] = {right, dr};
    }
  }
  return best;
}

std::vector<Vec3d> sample_surface(const TriMesh& mesh, std::size_t samples, std::uint64_t seed) {
  std::vector<double> cumulative(mesh.faces.size());
  double total = 0.0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    total += 0.5 * face_cross(mesh, f).norm();
    cumulative[f] = total;
  }
  if (!(total > 0.0)) throw std::invalid_argument("surface distance: the mesh has zero area");
  Random rng(seed);
  std::vector<Vec3d> out;
  out.reserve(samples);
  for (std::size_t i = 0; i < samples; ++i) {
    const double u = rng.uniform() * total;
    auto it = std::upper_bound(cumulative.begin(), cumulative.end(), u);
    if (it == cumulative.end()) --it;  // u rounded up to total
    const Face& face = mesh.faces[static_cast<std::size_t>(it - cumulative.begin())];
    // Uniform in the triangle: the square-root warp of two uniforms (Osada et al. 2002).
    const double r1 = std::sqrt(rng.uniform());
    const double r2 = rng.uniform();
    out.push_back((1.0 - r1) * position(mesh, face[0]) + r1 * (1.0 - r2) * position(mesh, face[1]) +
                  r1 * r2 * position(mesh, face[2]));
  }
  return out;
}

OneSidedDistance one_sided_distance(const TriMesh& from, const TriangleBvh& to,
                                    const SurfaceDistanceParams& params) {
  OneSidedDistance out;
  double sum = 0.0;
  double sum2 = 0.0;
  auto measure = [&](const Vec3d& p) {
    const double d = std::sqrt(to.closest(p).distance_squared);
    sum += d;
    sum2 += d * d;
    out.max = std::max(out.max, d);
    ++out.samples;
  };
  for (const Vec3d& p : sample_surface(from, params.samples, params.seed)) measure(p);
  if (params.include_vertices) {
    std::vector<bool> used(from.positions.size(), false);
    for (const Face& f : from.faces) {
      for (std::uint32_t v : f) used[v] = true;
    }
    for (std::size_t v = 0; v < used.size(); ++v) {
      if (used[v]) measure(from.positions[v].cast<double>());
    }
  }
  if (out.samples > 0) {
    out.mean = sum / static_cast<double>(out.samples);
    out.rms = std::sqrt(sum2 / static_cast<double>(out.samples));
  }
  return out;
}

SurfaceDistance surface_distance(const TriMesh& a, const TriangleBvh& bvh_a, const TriMesh& b,
                                 const TriangleBvh& bvh_b, const SurfaceDistanceParams& params) {
  SurfaceDistance out;
  out.a_to_b = one_sided_distance(a, bvh_b, params);
  SurfaceDistanceParams other = params;
  other.seed = params.seed ^ 0xb0a7b0a7b0a7b0a7ULL;  // another stream for the other mesh
  out.b_to_a = one_sided_distance(b, bvh_a, other);
  const auto sumsq = [](const OneSidedDistance& d) {
    return d.rms * d.rms * static_cast<double>(d.samples);
  };
  const std::size_t n = out.a_to_b.samples + out.b_to_a.samples;
  out.rms =
      n > 0 ? std::sqrt((sumsq(out.a_to_b) + sumsq(out.b_to_a)) / static_cast<double>(n)) : 0.0;
  out.max = std::max(out.a_to_b.max, out.b_to_a.max);
  return out;
}

SurfaceDistance surface_distance(const TriMesh& a, const TriMesh& b,
                                 const SurfaceDistanceParams& params) {
  const TriangleBvh bvh_a(a);
  const TriangleBvh bvh_b(b);
  return surface_distance(a, bvh_a, b, bvh_b, params);
}

DistanceSummary summarize_distances(std::vector<double> distances) {
  DistanceSummary out;
  out.count = distances.size();
  if (distances.empty()) return out;
  std::sort(distances.begin(), distances.end());  // the sums in ascending order, then the rank
  double sum = 0.0, sum2 = 0.0;
  for (const double x : distances) {
    sum += x;
    sum2 += x * x;
  }
  const double n = static_cast<double>(distances.size());
  out.mean = sum / n;
  out.rms = std::sqrt(sum2 / n);
  out.p90 = distances[static_cast<std::size_t>(0.9 * n)];
  out.max = distances.back();
  return out;
}

std::vector<SurfacePlace> surface_places(const TriMesh& surface, const TriMesh& points) {
  const TriangleBvh bvh(surface);
  std::vector<SurfacePlace> out;
  out.reserve(points.vertex_count());
  for (const Vec3f& pf : points.positions) {
    const TriangleBvh::Hit hit = bvh.closest(pf.cast<double>());
    const Face& f = surface.faces[hit.face];
    SurfacePlace place;
    place.face = hit.face;
    for (const std::uint32_t v : f) {
      if (surface.positions[v] == pf) place.vertex = v;
    }
    if (!place.vertex) {
      place.bary = barycentric(hit.point, surface.positions[f[0]].cast<double>(),
                               surface.positions[f[1]].cast<double>(),
                               surface.positions[f[2]].cast<double>());
    }
    out.push_back(place);
  }
  return out;
}

}  // namespace booth::core
