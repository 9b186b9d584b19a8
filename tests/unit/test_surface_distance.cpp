// SPDX-License-Identifier: Apache-2.0
// The sampled surface distance (core/surface_distance.hpp): closest points on a triangle, the
// hierarchy against a brute-force scan, area-weighted sampling, and distances whose exact value
// follows from the geometry.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>

#include "booth/core/mesh.hpp"
#include "booth/core/surface_distance.hpp"
#include "test_support.hpp"

namespace booth {
namespace {

using core::Vec3d;

core::TriMesh square(float z) {  // the unit square [0,1]^2 at height z, two triangles, facing +z
  core::TriMesh m;
  m.positions = {{0, 0, z}, {1, 0, z}, {1, 1, z}, {0, 1, z}};
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

core::TriMesh translated(core::TriMesh m, const core::Vec3f& t) {
  for (auto& p : m.positions) p += t;
  return m;
}

// ---------------------------------------------------------------------------------------------
// Closest point on a triangle: one case per Voronoi region.

TEST(ClosestPoint, EachRegionOfTheTriangle) {
  const Vec3d a(0, 0, 0), b(2, 0, 0), c(0, 2, 0);
  auto cp = [&](double x, double y, double z) {
    return core::closest_point_on_triangle(Vec3d(x, y, z), a, b, c);
  };
  EXPECT_EQ(cp(0.5, 0.5, 3), Vec3d(0.5, 0.5, 0));  // above the face: straight down
  EXPECT_EQ(cp(-1, -1, 0), a);                     // vertex regions
  EXPECT_EQ(cp(3, -1, 1), b);
  EXPECT_EQ(cp(-1, 3, -1), c);
  EXPECT_EQ(cp(1, -1, 0), Vec3d(1, 0, 0));         // edge ab
  EXPECT_EQ(cp(-1, 1, 0), Vec3d(0, 1, 0));         // edge ca
  EXPECT_EQ(cp(2, 2, 0), Vec3d(1, 1, 0));          // edge bc, the hypotenuse
  EXPECT_EQ(cp(0.5, 0.5, 0), Vec3d(0.5, 0.5, 0));  // on the face itself
}

TEST(ClosestPoint, DegenerateTriangleUsesItsEdges) {
  // Collinear a, b, c on the x axis: the closest point is on the segment [0, 3].
  const Vec3d a(0, 0, 0), b(1, 0, 0), c(3, 0, 0);
  EXPECT_EQ(core::closest_point_on_triangle(Vec3d(2, 1, 0), a, b, c), Vec3d(2, 0, 0));
  EXPECT_EQ(core::closest_point_on_triangle(Vec3d(5, 0, 0), a, b, c), c);
  // All three at one point.
  EXPECT_EQ(core::closest_point_on_triangle(Vec3d(1, 1, 1), a, a, a), a);
}

// ---------------------------------------------------------------------------------------------
// The hierarchy finds what a scan of every face finds.

TEST(TriangleBvh, AgreesWithBruteForce) {
  const core::TriMesh sphere = test::icosphere(3);  // 1280 faces
  const core::TriangleBvh bvh(sphere);
  std::mt19937 rng(7);  // only the query points; any sequence will do
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int i = 0; i < 500; ++i) {
    const Vec3d p(u(rng), u(rng), u(rng));
    double best = std::numeric_limits<double>::infinity();
    for (const auto& f : sphere.faces) {
      const Vec3d q = core::closest_point_on_triangle(p, sphere.positions[f[0]].cast<double>(),
                                                      sphere.positions[f[1]].cast<double>(),
                                                      sphere.positions[f[2]].cast<double>());
      best = std::min(best, (q - p).squaredNorm());
    }
    EXPECT_EQ(bvh.closest(p).distance_squared, best) << "query " << i;
  }
}

TEST(TriangleBvh, RefusesAnEmptyMesh) {
  EXPECT_THROW(core::TriangleBvh(core::TriMesh{}), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Sampling.

TEST(SampleSurface, IsAreaWeightedAndOnTheSurface) {
  // Two triangles in z = 0: area 0.5 (x in [0,1]) and area 1.5 (x in [2,5]): a quarter of the
  // samples in the first. 20,000 samples: the count is binomial, sd = sqrt(20000 * 0.25 * 0.75) =
  // 61, so 5,000 +- 300 holds with odds of a million to one.
  core::TriMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}, {5, 0, 0}, {2, 1, 0}};
  m.faces = {{0, 1, 2}, {3, 4, 5}};
  const auto samples = core::sample_surface(m, 20000, 42);
  ASSERT_EQ(samples.size(), 20000u);
  int first = 0;
  for (const Vec3d& p : samples) {
    EXPECT_EQ(p.z(), 0.0);
    if (p.x() <= 1.0) {
      ++first;
      EXPECT_LE(p.x() + p.y(), 1.0 + 1e-12);
    } else {
      EXPECT_LE((p.x() - 2.0) / 3.0 + p.y(), 1.0 + 1e-12);
    }
  }
  EXPECT_NEAR(first, 5000, 300);
}

TEST(SampleSurface, TheSeedDecides) {
  const core::TriMesh s = test::icosphere(2);
  EXPECT_EQ(core::sample_surface(s, 100, 1), core::sample_surface(s, 100, 1));
  EXPECT_NE(core::sample_surface(s, 100, 1), core::sample_surface(s, 100, 2));
}

TEST(SampleSurface, RefusesZeroArea) {
  core::TriMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  m.faces = {{0, 1, 2}};
  EXPECT_THROW((void)core::sample_surface(m, 10, 1), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Distances with known values.

TEST(SurfaceDistance, ParallelSquaresATenthApart) {
  // Every point of one square is straight above or below a point of the other: every sample, and
  // so the RMS, the mean and the max, is 0.1 (as a float: 0.1f = 0.100000001490116).
  const core::SurfaceDistance d = core::surface_distance(square(0.0f), square(0.1f));
  const double tenth = static_cast<double>(0.1f);
  EXPECT_NEAR(d.rms, tenth, 1e-12);
  EXPECT_NEAR(d.max, tenth, 1e-12);
  EXPECT_NEAR(d.a_to_b.mean, tenth, 1e-12);
  EXPECT_NEAR(d.b_to_a.rms, tenth, 1e-12);
  EXPECT_EQ(d.a_to_b.samples, 20000u + 4u);  // the default samples plus the 4 vertices
}

TEST(SurfaceDistance, AMeshAgainstItselfIsZero) {
  const core::TriMesh s = test::icosphere(3);
  const core::SurfaceDistance d = core::surface_distance(s, s);
  EXPECT_LT(d.max, 1e-15);
  EXPECT_LT(d.rms, 1e-15);
}

TEST(SurfaceDistance, ShiftedSquareMeasuresTheOverhang) {
  // The square moved by 0.5 along x, in its own plane: the half of each square that overlaps the
  // other is at distance 0; the other half is at distance x - 1 for x in [1, 1.5] (and mirrored),
  // uniformly: RMS = sqrt(1/2 * (0.5^2 / 3)) = 0.2041 and max = 0.5 (at the far corners, which
  // are vertices and so are measured).
  const core::SurfaceDistance d =
      core::surface_distance(square(0.0f), translated(square(0.0f), {0.5f, 0.0f, 0.0f}));
  EXPECT_EQ(d.max, 0.5);
  EXPECT_NEAR(d.rms, std::sqrt(0.5 * 0.25 / 3.0), 0.003);  // sampled: +-1.5 %
}

TEST(SurfaceDistance, ScaledSphereOneWayIsTheScaleTimesEachFacesHeight) {
  // The icosphere A against B = 1.1 A, from A to B. Let h_f be the distance of face f's plane
  // from the centre. A point p on f is 0.1 h_f from B's face 1.1 f, straight out along f's normal
  // (f's foot point lies inside f, so the scaled face covers f's shadow): at most 0.1 h_max. And B
  // is convex with A inside it, so p is at least 1.1 h_g - h_g = 0.1 h_g from each of B's face
  // planes: at least 0.1 h_min. So every sample, hence the RMS and the max, lies in
  // [0.1 h_min, 0.1 h_max].
  const core::TriMesh a = test::icosphere(2);
  core::TriMesh b = a;
  core::scale(b, 1.1f);
  double h_min = 1.0, h_max = 0.0;
  for (std::size_t f = 0; f < a.faces.size(); ++f) {
    const Vec3d n = core::face_cross(a, f).normalized();
    const double h = n.dot(a.positions[a.faces[f][0]].cast<double>());
    h_min = std::min(h_min, h);
    h_max = std::max(h_max, h);
  }
  const core::TriangleBvh bvh_b(b);
  core::SurfaceDistanceParams p;
  p.include_vertices = false;
  const core::OneSidedDistance d = core::one_sided_distance(a, bvh_b, p);
  EXPECT_LE(d.max, 0.1 * h_max + 1e-6);  // float positions: b is 1.1f * a, rounded
  EXPECT_GE(d.rms, 0.1 * h_min - 1e-6);
  EXPECT_GE(d.mean, 0.1 * h_min - 1e-6);
  EXPECT_GT(h_min, 0.97);  // a level-2 icosphere's faces sit close to the unit sphere
}

TEST(SurfaceDistance, RefusesEmptyMeshes) {
  EXPECT_THROW((void)core::surface_distance(core::TriMesh{}, square(0.0f)), std::invalid_argument);
  EXPECT_THROW((void)core::surface_distance(square(0.0f), core::TriMesh{}), std::invalid_argument);
}

}  // namespace
}  // namespace booth
