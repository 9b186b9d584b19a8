// SPDX-License-Identifier: Apache-2.0
#pragma once
// Surface-to-surface distance for the benchmarks (Metro-style): seeded, area-weighted random
// samples on one surface, each measured to the closest point of the other surface's triangles
// through CGAL's AABB tree. Distances are in mesh units; callers turn them into percent of a
// bounding-box diagonal.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "booth/core/mesh.hpp"

namespace booth::bench {

using core::Vec3d;

// n points distributed uniformly by area over the faces of `mesh` (over the faces f with
// face_mask[f] != 0 when face_mask is not empty; then it must have one entry per face). The same
// mesh, n, seed and mask give the same points, on any machine (the generator is std::mt19937_64 and
// the conversion to [0, 1) is done here, not by a library distribution). Zero-area faces get no
// samples. Empty when n is 0 or no selected face has area. O(F + n log F).
[[nodiscard]] std::vector<Vec3d> sample_surface(const core::TriMesh& mesh, std::size_t n,
                                                std::uint64_t seed,
                                                std::span<const std::uint8_t> face_mask = {});

// The positions of the vertices that faces reference, each once, in index order. O(V + F).
[[nodiscard]] std::vector<Vec3d> referenced_vertices(const core::TriMesh& mesh);

// Closest-point distance queries against one mesh's triangles. Exactly degenerate faces (zero
// cross product) and repeats of a face (the same three positions) are left out of the tree, so a
// broken mesh is measured as the surface it covers. Building is O(F log F) and done in the
// constructor (tree and its KD-tree acceleration), so distance() is const and safe to call from
// many threads. A mesh with no non-degenerate face answers +infinity.
class SurfaceDistance {
 public:
  explicit SurfaceDistance(const core::TriMesh& mesh);
  ~SurfaceDistance();
  SurfaceDistance(SurfaceDistance&&) noexcept;
  SurfaceDistance& operator=(SurfaceDistance&&) noexcept;
  SurfaceDistance(const SurfaceDistance&) = delete;
  SurfaceDistance& operator=(const SurfaceDistance&) = delete;

  [[nodiscard]] double distance(const Vec3d& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Distances of a point set to a surface, accumulated so that directions can be merged.
struct DistanceSum {
  double max = 0.0;
  double sum_squares = 0.0;
  std::size_t count = 0;

  void merge(const DistanceSum& other);
  // sqrt(sum_squares / count); 0 for no points.
  [[nodiscard]] double rms() const;
};

// Distances of every point to `to`, split over `threads` threads (0: the hardware's count). The
// result does not depend on the thread count beyond floating-point summation order.
[[nodiscard]] DistanceSum distances(std::span<const Vec3d> points, const SurfaceDistance& to,
                                    unsigned threads = 0);

struct SymmetricDistance {
  double hausdorff = 0.0;     // max over both directions, of random samples and vertices
  double rms = 0.0;           // over both directions' random samples (not the vertices)
  double hausdorff_ab = 0.0;  // one-sided, a to b
  double hausdorff_ba = 0.0;  // one-sided, b to a
  std::size_t samples = 0;    // random samples, both directions together
};

// The symmetric distance between two surfaces from samples_per_direction random samples on each
// (seeded) plus every vertex of each (the vertices only raise the Hausdorff estimate: a sampled
// Hausdorff distance is a lower bound, and a surface's extreme points are often its vertices).
[[nodiscard]] SymmetricDistance symmetric_distance(const core::TriMesh& a, const core::TriMesh& b,
                                                   std::size_t samples_per_direction,
                                                   std::uint64_t seed, unsigned threads = 0);

}  // namespace booth::bench
