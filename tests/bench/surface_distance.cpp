// SPDX-License-Identifier: Apache-2.0
#include "surface_distance.hpp"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <thread>

namespace booth::bench {
namespace {

using K = CGAL::Simple_cartesian<double>;

struct Entry {
  K::Triangle_3 triangle;
  K::Point_3 centroid;
};

// CGAL's AABB_triangle_primitive takes a triangle's first vertex as its reference point, which
// seeds the KD-tree that speeds up distance queries. A broken output (thousands of faces around
// one vertex, or stacked duplicates) then gives thousands of equal points, and the KD-tree's
// construction recurses until the stack overflows. The centroid of distinct non-degenerate
// triangles is (practically) distinct, so this primitive uses it instead.
class CentroidPrimitive {
 public:
  using Id = std::vector<Entry>::const_iterator;
  using Point = K::Point_3;
  using Datum = K::Triangle_3;

  CentroidPrimitive() = default;
  explicit CentroidPrimitive(Id entry) : entry_(entry) {}
  [[nodiscard]] const Datum& datum() const { return entry_->triangle; }
  [[nodiscard]] Id id() const { return entry_; }
  [[nodiscard]] const Point& reference_point() const { return entry_->centroid; }

 private:
  Id entry_;
};

using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, CentroidPrimitive>>;

// 53 random bits to [0, 1): the same on every standard library, unlike uniform_real_distribution.
double unit(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

unsigned thread_count(unsigned requested) {
  if (requested != 0) return requested;
  return std::max(1u, std::thread::hardware_concurrency());
}

}  // namespace

std::vector<Vec3d> sample_surface(const core::TriMesh& mesh, std::size_t n, std::uint64_t seed,
                                  std::span<const std::uint8_t> face_mask) {
  if (!face_mask.empty() && face_mask.size() != mesh.faces.size()) {
    throw std::invalid_argument("sample_surface: face_mask has " +
                                std::to_string(face_mask.size()) + " entries for " +
                                std::to_string(mesh.faces.size()) + " faces");
  }
  // Cumulative area over the selected faces; a face that is not selected adds nothing, so a
  // binary search never lands on it.
  std::vector<double> cumulative(mesh.faces.size());
  double total = 0.0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    if (face_mask.empty() || face_mask[f] != 0) total += 0.5 * core::face_cross(mesh, f).norm();
    cumulative[f] = total;
  }
  std::vector<Vec3d> points;
  if (n == 0 || !(total > 0.0)) return points;
  points.reserve(n);
  std::mt19937_64 rng(seed);
  for (std::size_t i = 0; i < n; ++i) {
    const double at = unit(rng) * total;
    auto it = std::upper_bound(cumulative.begin(), cumulative.end(), at);
    if (it == cumulative.end()) --it;  // at rounded up to total
    const core::Face& t = mesh.faces[static_cast<std::size_t>(it - cumulative.begin())];
    // Uniform point in a triangle: sqrt of the first variate (Osada et al., "Shape distributions",
    // 2002, equation 1).
    const double r1 = std::sqrt(unit(rng));
    const double r2 = unit(rng);
    const Vec3d a = mesh.positions[t[0]].cast<double>();
    const Vec3d b = mesh.positions[t[1]].cast<double>();
    const Vec3d c = mesh.positions[t[2]].cast<double>();
    points.push_back((1.0 - r1) * a + r1 * (1.0 - r2) * b + r1 * r2 * c);
  }
  return points;
}

std::vector<Vec3d> referenced_vertices(const core::TriMesh& mesh) {
  std::vector<std::uint8_t> used(mesh.positions.size(), 0);
  for (const core::Face& t : mesh.faces) {
    for (std::uint32_t v : t) used[v] = 1;
  }
  std::vector<Vec3d> points;
  for (std::size_t v = 0; v < used.size(); ++v) {
    if (used[v] != 0) points.push_back(mesh.positions[v].cast<double>());
  }
  return points;
}

struct SurfaceDistance::Impl {
  std::vector<Entry> triangles;
  Tree tree;
};

SurfaceDistance::SurfaceDistance(const core::TriMesh& mesh) : impl_(std::make_unique<Impl>()) {
  // Faces with the same three positions (in any order) are one surface: keep one of them.
  using Key = std::array<std::array<float, 3>, 3>;
  std::vector<std::pair<Key, std::size_t>> keys;
  keys.reserve(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    if (core::face_cross(mesh, f).squaredNorm() == 0.0) continue;
    Key key;
    for (std::size_t i = 0; i < 3; ++i) {
      const core::Vec3f& p = mesh.positions[mesh.faces[f][i]];
      key[i] = {p.x(), p.y(), p.z()};
    }
    std::sort(key.begin(), key.end());
    keys.emplace_back(key, f);
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end(),
                         [](const auto& a, const auto& b) { return a.first == b.first; }),
             keys.end());
  impl_->triangles.reserve(keys.size());
  for (const auto& [key, f] : keys) {
    const core::Face& t = mesh.faces[f];
    auto point = [&](std::uint32_t v) {
      const core::Vec3f& p = mesh.positions[v];
      return K::Point_3(p.x(), p.y(), p.z());
    };
    const K::Triangle_3 triangle(point(t[0]), point(t[1]), point(t[2]));
    impl_->triangles.push_back(
        Entry{triangle, CGAL::centroid(triangle[0], triangle[1], triangle[2])});
  }
  if (impl_->triangles.empty()) return;
  impl_->tree.insert(impl_->triangles.cbegin(), impl_->triangles.cend());
  // Both built here, so that queries from several threads never trigger the lazy build.
  impl_->tree.build();
  impl_->tree.accelerate_distance_queries();
}

SurfaceDistance::~SurfaceDistance() = default;
SurfaceDistance::SurfaceDistance(SurfaceDistance&&) noexcept = default;
SurfaceDistance& SurfaceDistance::operator=(SurfaceDistance&&) noexcept = default;

double SurfaceDistance::distance(const Vec3d& p) const {
  if (impl_->triangles.empty()) return std::numeric_limits<double>::infinity();
  return std::sqrt(impl_->tree.squared_distance(K::Point_3(p.x(), p.y(), p.z())));
}

void DistanceSum::merge(const DistanceSum& other) {
  max = std::max(max, other.max);
  sum_squares += other.sum_squares;
  count += other.count;
}

double DistanceSum::rms() const {
  return count == 0 ? 0.0 : std::sqrt(sum_squares / static_cast<double>(count));
}

DistanceSum distances(std::span<const Vec3d> points, const SurfaceDistance& to, unsigned threads) {
  const std::size_t parts =
      std::min<std::size_t>(thread_count(threads), std::max<std::size_t>(1, points.size() / 4096));
  std::vector<DistanceSum> partial(parts);
  auto work = [&](std::size_t part) {
    const std::size_t begin = points.size() * part / parts;
    const std::size_t end = points.size() * (part + 1) / parts;
    DistanceSum& sum = partial[part];
    for (std::size_t i = begin; i < end; ++i) {
      const double d = to.distance(points[i]);
      sum.max = std::max(sum.max, d);
      sum.sum_squares += d * d;
    }
    sum.count = end - begin;
  };
  std::vector<std::thread> pool;
  for (std::size_t part = 1; part < parts; ++part) pool.emplace_back(work, part);
  work(0);
  for (std::thread& t : pool) t.join();
  DistanceSum total;
  for (const DistanceSum& sum : partial) total.merge(sum);  // fixed order: reproducible sums
  return total;
}

SymmetricDistance symmetric_distance(const core::TriMesh& a, const core::TriMesh& b,
                                     std::size_t samples_per_direction, std::uint64_t seed,
                                     unsigned threads) {
  const SurfaceDistance to_a(a);
  const SurfaceDistance to_b(b);
  const std::vector<Vec3d> on_a = sample_surface(a, samples_per_direction, seed);
  const std::vector<Vec3d> on_b = sample_surface(b, samples_per_direction, seed + 1);
  DistanceSum ab = distances(on_a, to_b, threads);
  DistanceSum ba = distances(on_b, to_a, threads);
  SymmetricDistance out;
  out.samples = ab.count + ba.count;
  DistanceSum both = ab;
  both.merge(ba);
  out.rms = both.rms();
  out.hausdorff_ab = std::max(ab.max, distances(referenced_vertices(a), to_b, threads).max);
  out.hausdorff_ba = std::max(ba.max, distances(referenced_vertices(b), to_a, threads).max);
  out.hausdorff = std::max(out.hausdorff_ab, out.hausdorff_ba);
  return out;
}

}  // namespace booth::bench
