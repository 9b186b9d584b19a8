#pragma once
// Boundary loops and hole filling. A scan's small holes are closed before the fusion, so that the
// head meets the body with exactly one boundary loop, its neck (issue 3, section 2).
//
// Filling follows Liepa, "Filling holes in meshes" (SGP 2003), first step: the hole's boundary
// polygon is triangulated over its own vertices by dynamic programming (Barequet-Sharir's
// minimum-weight triangulation), the weight of a triangulation being, lexicographically,
//   1. its largest dihedral angle: between two of its triangles, and between a triangle and the
//      mesh face across a boundary edge (so the patch continues the surface around it), then
//   2. its total area.
// No vertices are added, so the patch is as coarse as the hole's rim: Liepa's refinement and
// fairing steps are not done (the holes filled here are small: a missed patch of a scan, a few
// faces). The dynamic programme is O(n^3) time and O(n^2) memory for a loop of n vertices, which
// is why n is capped (FillParams::max_loop_vertices) and a larger loop is refused.

#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

#include "booth/core/mesh.hpp"

namespace booth::core {

// A closed boundary curve: its vertices in the order the boundary edges run in their faces
// (vertices[i] -> vertices[i+1], and the last back to the first, is an edge of exactly one face,
// in that face's order). Seen from outside, with counter-clockwise faces, a hole's rim thus runs
// clockwise around the hole.
struct BoundaryLoop {
  std::vector<std::uint32_t> vertices;
};

// Every boundary loop of a mesh, each starting at its smallest vertex index, the loops ordered by
// that index: the same mesh gives the same loops in the same order. The mesh's boundary must be
// manifold: throws std::invalid_argument naming the vertex for a vertex that starts more than one
// boundary edge (a pinch; repair() splits it) and naming the edge for a directed edge used by two
// faces (a non-manifold or inconsistently oriented edge). Faces that repeat a vertex are ignored.
// O(V + F) (each vertex scans its own outgoing edges).
[[nodiscard]] std::vector<BoundaryLoop> boundary_loops(const TriMesh& mesh);

// The shape of a boundary loop, in mesh units.
struct LoopShape {
  Vec3d centroid = Vec3d::Zero();  // of the polygon's edges, weighted by length (the wire's
                                   // centre of mass: even where the vertices are uneven)
  // Unit normal of the disc that would close the hole, facing out of the surface: for the rim
  // left by cutting off the top of a sphere, +up; for a head cut at the neck, -up. It is minus
  // the loop's vector area direction (the loop runs clockwise seen from outside). Zero when the
  // loop encloses no area.
  Vec3d normal = Vec3d::Zero();
  double perimeter = 0.0;
  double area = 0.0;    // norm of the vector area: the loop's area projected along `normal`
                        // (exact for a planar loop)
  double radius = 0.0;  // sqrt(area / pi): the radius of the disc of the same area
  std::size_t vertices = 0;
};

// O(n). Loop vertices must be valid indices.
[[nodiscard]] LoopShape measure_loop(const TriMesh& mesh, const BoundaryLoop& loop);

// A hole could not be filled (too large, or no triangulation keeps the mesh manifold). what()
// names the loop (its size and first vertex) and the reason.
class HoleError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct FillParams {
  // Loops with more vertices are refused with a HoleError: the O(n^3) programme takes about 40 ms
  // at 256 (7 ms at 128) on one core of the x86 development machine, eight times that for each
  // doubling, and a hole that large is no longer "small" (it needs a rescan or Liepa's
  // refinement, not a patch of long triangles). >= 3.
  std::size_t max_loop_vertices = 256;
};

struct FillReport {
  std::size_t loops_filled = 0;
  std::size_t faces_added = 0;    // n - 2 for each loop of n vertices
  std::size_t largest_loop = 0;   // vertices of the largest loop filled
  double max_dihedral_deg = 0.0;  // the largest dihedral angle of any patch (criterion 1)
  double area_added = 0.0;        // mesh units squared
};

// Closes each loop with a patch of triangles over its own vertices, oriented like the faces
// around it; appends the faces, adds no vertices. Every loop is checked against the cap before
// any is filled, and a HoleError from a later loop takes back the patches of the earlier ones:
// a call that throws leaves the mesh as it was. The loops must be boundary loops of
// the mesh as boundary_loops() gives them. A diagonal that is already an edge of the mesh is never
// used (it would make that edge non-manifold); a HoleError says when no triangulation is left.
// O(sum n^3 + loops * F).
FillReport fill_holes(TriMesh& mesh, std::span<const BoundaryLoop> loops,
                      const FillParams& params = {});

// fill_holes over every boundary loop of the mesh: the result is closed.
FillReport fill_all_holes(TriMesh& mesh, const FillParams& params = {});

}  // namespace booth::core
