// SPDX-License-Identifier: Apache-2.0
#pragma once
// How far apart two surfaces are: a symmetric, sampled surface distance (the measure a LOD set
// reports for each level against its finest one).
//
// Method: `samples` points are drawn on A, area-weighted (a face is picked with probability
// proportional to its area, then a point uniformly inside it), and the distance from each to the
// closest point of B's surface is found exactly (closest point on a triangle, over a bounding
// volume hierarchy of B's faces); the same from B to A. Every vertex of each mesh is a sample too,
// so the max does not miss a spike that the random points straddle. The random numbers are the
// booth's own (splitmix64 of the seed), so a seed gives the same samples on every platform and
// standard library.
//
//   rms = sqrt(sum of d^2 over both directions' samples / their count)
//   max = the largest d in either direction (a sampled, hence lower, estimate of the Hausdorff
//         distance; exact when it is attained at a vertex)
//
// Lengths are in the meshes' units (metres in the booth). Work is done in double precision.
// Complexity: O(F log F) to build each hierarchy, about O(log F) per sample on a mesh without
// far-off parts, so O((n + V) log F) in all.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "booth/core/mesh.hpp"

namespace booth::core {

struct SurfaceDistanceParams {
  // Random points per direction (vertices come on top). At 20,000 a LOD level's RMS is within 1 %
  // of the value at 50,000 (head scan, medium level: 0.1079 against 0.1073 mm), in half the time.
  std::size_t samples = 20000;
  std::uint64_t seed = 0x5eed;
  bool include_vertices = true;
};

struct OneSidedDistance {
  std::size_t samples = 0;  // points measured
  double rms = 0.0;
  double max = 0.0;
  double mean = 0.0;
};

struct SurfaceDistance {
  OneSidedDistance a_to_b;
  OneSidedDistance b_to_a;
  double rms = 0.0;  // over both directions' samples
  double max = 0.0;  // of both directions
};

// Mean, RMS, 90th percentile and max of a set of distances (points of one surface to the closest
// points of another, say), in their own unit; all zero for none. p90 is the sorted value at index
// floor(0.9 n); the sums run in ascending order (the same digits for the same set in any order).
struct DistanceSummary {
  std::size_t count = 0;
  double mean = 0.0;
  double rms = 0.0;
  double p90 = 0.0;
  double max = 0.0;
};
[[nodiscard]] DistanceSummary summarize_distances(std::vector<double> distances);

// The closest point to p on the triangle (a, b, c), exactly (Voronoi regions of the triangle's
// vertices, edges and face; Ericson, Real-Time Collision Detection, 5.1.5). A degenerate triangle
// gives the closest point on its longest edge.
[[nodiscard]] Vec3d closest_point_on_triangle(const Vec3d& p, const Vec3d& a, const Vec3d& b,
                                              const Vec3d& c);

// Barycentric coordinates of p (on or near the triangle (a, b, c)) in it, clamped to the
// triangle: (1 - v - w, v, w) with every coordinate in [0, 1]; a degenerate triangle gives its
// first corner. For interpolating what a mesh's vertices carry at a closest point.
[[nodiscard]] Vec3d barycentric(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c);

// Where each vertex of `points` lies on `surface` (which has a face), for carrying what the
// surface's vertices hold onto another mesh (skins, colours): the face of its closest point and,
// when the vertex is one of that face's corners bit for bit (what a halfedge collapse or a
// cleaner keeps), that corner; else the closest point's barycentric coordinates in the face.
// O((V_points + F_surface) log F_surface).
struct SurfacePlace {
  std::uint32_t face = 0;
  std::optional<std::uint32_t> vertex;  // the surface vertex it coincides with
  Vec3d bary = Vec3d::Zero();           // without one: the weights of the face's corners
};
[[nodiscard]] std::vector<SurfacePlace> surface_places(const TriMesh& surface,
                                                       const TriMesh& points);

// A bounding volume hierarchy over one mesh's faces for closest-point queries. It keeps a copy of
// the triangles, not a reference to the mesh.
class TriangleBvh {
 public:
  // Throws std::invalid_argument for a mesh without faces.
  explicit TriangleBvh(const TriMesh& mesh);

  // The closest point of the surface to p and its squared distance.
  struct Hit {
    Vec3d point;
    double distance_squared = 0.0;
    std::uint32_t face = 0;
  };
  [[nodiscard]] Hit closest(const Vec3d& p) const;

 private:
  struct Node {
    Vec3d lo, hi;
    std::uint32_t first = 0;  // leaf: first triangle; inner: the right child (left is this + 1)
    std::uint32_t count = 0;  // leaf: number of triangles; inner: 0
  };
  std::uint32_t build(const TriMesh& mesh, std::uint32_t first, std::uint32_t count,
                      const std::vector<Vec3d>& centroids, std::vector<std::uint32_t>& order);

  std::vector<Node> nodes_;
  // In leaf order, as the mesh holds them (float: the mesh's own precision, half the memory of
  // double; the distances are taken in double).
  std::vector<std::array<Vec3f, 3>> triangles_;
  std::vector<std::uint32_t> face_ids_;  // the mesh's face index of each triangle
};

// `samples` area-weighted random points on the mesh's surface (see above), deterministic in seed.
// Throws std::invalid_argument for a mesh of zero area.
[[nodiscard]] std::vector<Vec3d> sample_surface(const TriMesh& mesh, std::size_t samples,
                                                std::uint64_t seed);

// From the samples of `from` (and its vertices) to the surface of `to`.
[[nodiscard]] OneSidedDistance one_sided_distance(const TriMesh& from, const TriangleBvh& to,
                                                  const SurfaceDistanceParams& params = {});

// Both directions. Throws std::invalid_argument when either mesh has no faces or zero area.
[[nodiscard]] SurfaceDistance surface_distance(const TriMesh& a, const TriMesh& b,
                                               const SurfaceDistanceParams& params = {});

// The same with hierarchies built already (bvh_a over a, bvh_b over b), for measuring many meshes
// against one.
[[nodiscard]] SurfaceDistance surface_distance(const TriMesh& a, const TriangleBvh& bvh_a,
                                               const TriMesh& b, const TriangleBvh& bvh_b,
                                               const SurfaceDistanceParams& params = {});

}  // namespace booth::core
