// SPDX-License-Identifier: Apache-2.0
#include "self_test.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <ostream>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "surface_distance.hpp"

namespace booth::bench {
namespace {

using core::Face;
using core::TriMesh;
using core::Vec3f;

// A grid over [x0, x1] x [y0, y1] at height z with the given x and y breakpoints (two triangles per
// cell, counter-clockwise seen from +z).
TriMesh grid(const std::vector<float>& xs, const std::vector<float>& ys, float z) {
  TriMesh m;
  for (float y : ys) {
    for (float x : xs) m.positions.emplace_back(x, y, z);
  }
  const auto nx = static_cast<std::uint32_t>(xs.size());
  for (std::uint32_t j = 0; j + 1 < ys.size(); ++j) {
    for (std::uint32_t i = 0; i + 1 < nx; ++i) {
      const std::uint32_t a = j * nx + i;
      m.faces.push_back(Face{a, a + 1, a + nx + 1});
      m.faces.push_back(Face{a, a + nx + 1, a + nx});
    }
  }
  return m;
}

std::vector<float> steps(float from, float to, int n) {
  std::vector<float> v;
  for (int i = 0; i <= n; ++i) {
    v.push_back(from + (to - from) * static_cast<float>(i) / static_cast<float>(n));
  }
  return v;
}

// Unit icosphere: the icosahedron, `levels` times split 1:4 with the new vertices pushed out.
TriMesh icosphere(int levels) {
  const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
  TriMesh m;
  m.positions = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                 {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  m.faces = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
             {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
             {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (Vec3f& p : m.positions) p.normalize();
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> middle;
    auto mid = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      auto [it, fresh] = middle.try_emplace(key, static_cast<std::uint32_t>(m.positions.size()));
      if (fresh) m.positions.push_back((m.positions[a] + m.positions[b]).normalized());
      return it->second;
    };
    std::vector<Face> next;
    for (const Face& f : m.faces) {
      const std::uint32_t ab = mid(f[0], f[1]);
      const std::uint32_t bc = mid(f[1], f[2]);
      const std::uint32_t ca = mid(f[2], f[0]);
      next.push_back({f[0], ab, ca});
      next.push_back({f[1], bc, ab});
      next.push_back({f[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    m.faces = std::move(next);
  }
  return m;
}

// Closest point of triangle abc to p (Ericson, "Real-Time Collision Detection", 2005, 5.1.5): an
// independent reference for the AABB tree's answer.
Vec3d closest_on_triangle(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Vec3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

double brute_force_distance(const TriMesh& m, const Vec3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const Face& f : m.faces) {
    const Vec3d q =
        closest_on_triangle(p, m.positions[f[0]].cast<double>(), m.positions[f[1]].cast<double>(),
                            m.positions[f[2]].cast<double>());
    best = std::min(best, (p - q).norm());
  }
  return best;
}

class Checker {
 public:
  explicit Checker(std::ostream& out) : out_(out) {}

  // |got - expected| <= tolerance.
  void near(const std::string& what, double got, double expected, double tolerance) {
    const bool pass = std::abs(got - expected) <= tolerance;
    char line[256];
    std::snprintf(line, sizeof line, "%s  %-66s expected %.6g (+-%.2g), got %.6g\n",
                  pass ? "PASS" : "FAIL", what.c_str(), expected, tolerance, got);
    out_ << line;
    if (!pass) ++failures_;
  }
  [[nodiscard]] int failures() const { return failures_; }

 private:
  std::ostream& out_;
  int failures_ = 0;
};

constexpr std::size_t kSamples = 300000;
constexpr std::uint64_t kSeed = 7;

}  // namespace

int run_self_test(std::ostream& out) {
  Checker check(out);

  {  // Two parallel unit squares 0.1 apart: every point's closest point is straight across.
    const TriMesh a = grid({0, 1}, {0, 1}, 0.0f);
    const TriMesh b = grid(steps(0, 1, 8), steps(0, 1, 8), 0.1f);
    const SymmetricDistance d = symmetric_distance(a, b, kSamples, kSeed);
    check.near("parallel unit squares at 0.1: Hausdorff", d.hausdorff, 0.1, 1e-6);
    check.near("parallel unit squares at 0.1: RMS", d.rms, 0.1, 1e-6);
  }
  {  // A mesh against itself, and against a different triangulation of the same surface.
    const TriMesh sphere = icosphere(3);
    const SymmetricDistance self = symmetric_distance(sphere, sphere, kSamples, kSeed);
    check.near("icosphere (1280 faces) against itself: Hausdorff", self.hausdorff, 0.0, 1e-6);
    check.near("icosphere (1280 faces) against itself: RMS", self.rms, 0.0, 1e-7);
    const SymmetricDistance re = symmetric_distance(
        grid({0, 1}, {0, 1}, 0.0f), grid(steps(0, 1, 10), steps(0, 1, 7), 0.0f), kSamples, kSeed);
    check.near("unit square, 2 faces against 140 faces: Hausdorff", re.hausdorff, 0.0, 1e-6);
  }
  {  // Area weighting. The square's strip x in [0, 0.1] has 2 of its 4 faces but 10% of its area.
    const TriMesh a = grid({0, 0.1f, 1}, {0, 1}, 0.0f);
    const std::vector<Vec3d> points = sample_surface(a, 100000, kSeed);
    const auto in_strip =
        std::count_if(points.begin(), points.end(), [](const Vec3d& p) { return p.x() < 0.1; });
    check.near("area weighting: share of samples on 10% of the area, 2 of 4 faces",
               static_cast<double>(in_strip) / static_cast<double>(points.size()), 0.1, 0.005);
    check.near("seeded: the same seed gives the same samples",
               (sample_surface(a, 1000, kSeed)[999] - points[999]).norm(), 0.0, 0.0);
    // The same square shifted by 0.1 along x: a point at x < 0.1 is 0.1 - x from the other, so
    // E[d^2] = integral_0^0.1 (0.1 - x)^2 dx = 1/3000 per direction, RMS = sqrt(1/3000) = 0.018257;
    // a per-face (not per-area) sampler would give 0.041.
    TriMesh b = a;
    for (Vec3f& p : b.positions) p.x() += 0.1f;
    const SymmetricDistance d = symmetric_distance(a, b, kSamples, kSeed);
    check.near("unit square against itself shifted 0.1 in-plane: Hausdorff", d.hausdorff, 0.1,
               1e-6);
    check.near("unit square against itself shifted 0.1 in-plane: RMS", d.rms,
               std::sqrt(1.0 / 3000.0), 0.02 * std::sqrt(1.0 / 3000.0));
  }
  {  // Asymmetric: the square [0, 0.5]^2 inside the unit square, coplanar. From the unit square
    // E[d^2] = 2 * (0.5 * 0.125 / 3) + 2 * 0.5 * 0.125 / 3 = 1/12; from the small square 0. So
    // RMS over both directions = sqrt(1/24) = 0.2041; Hausdorff = |(1,1) - (0.5,0.5)| = 0.7071,
    // found exactly through the vertex (1, 1).
    const TriMesh big = grid({0, 1}, {0, 1}, 0.0f);
    const TriMesh small = grid({0, 0.5f}, {0, 0.5f}, 0.0f);
    const SymmetricDistance d = symmetric_distance(big, small, kSamples, kSeed);
    check.near("unit square against [0,0.5]^2: Hausdorff big->small", d.hausdorff_ab,
               std::sqrt(0.5), 1e-6);
    check.near("unit square against [0,0.5]^2: Hausdorff small->big", d.hausdorff_ba, 0.0, 1e-6);
    check.near("unit square against [0,0.5]^2: RMS over both directions", d.rms,
               std::sqrt(1.0 / 24.0), 0.02 * std::sqrt(1.0 / 24.0));
  }
  {  // The AABB tree against a brute-force closest point over every triangle.
    const TriMesh sphere = icosphere(2);
    const SurfaceDistance tree(sphere);
    std::mt19937_64 rng(kSeed);
    std::uniform_real_distribution<double> coordinate(-1.5, 1.5);
    double worst = 0.0;
    for (int i = 0; i < 2000; ++i) {
      const Vec3d p(coordinate(rng), coordinate(rng), coordinate(rng));
      worst = std::max(worst, std::abs(tree.distance(p) - brute_force_distance(sphere, p)));
    }
    check.near("AABB tree vs brute force, 2000 points, 320-face sphere: max |diff|", worst, 0.0,
               1e-9);
  }
  {  // A broken mesh: a 3000-triangle fan around one vertex, stacked three times. The tree must
    // still build (equal reference points once overflowed the KD-tree's recursion) and answer.
    TriMesh fan;
    fan.positions.emplace_back(0.0f, 0.0f, 0.0f);
    constexpr int kSpokes = 3000;
    for (int i = 0; i < kSpokes; ++i) {
      const double angle = 2.0 * 3.14159265358979 * i / kSpokes;
      fan.positions.emplace_back(static_cast<float>(std::cos(angle)),
                                 static_cast<float>(std::sin(angle)), 0.0f);
    }
    for (int copy = 0; copy < 3; ++copy) {
      for (std::uint32_t i = 0; i < kSpokes; ++i) {
        fan.faces.push_back(Face{0, 1 + i, 1 + (i + 1) % kSpokes});
      }
    }
    const SurfaceDistance tree(fan);
    check.near("3000-face fan stacked 3 times: distance from (0,0,1)",
               tree.distance(Vec3d(0, 0, 1)), 1.0, 1e-9);
  }
  out << (check.failures() == 0 ? "self-test: all passed\n"
                                : "self-test: " + std::to_string(check.failures()) + " FAILED\n");
  return check.failures();
}

}  // namespace booth::bench
