// SPDX-License-Identifier: Apache-2.0
#pragma once
// Boundary loops and hole filling. A scan's small holes are closed before the fusion, so that the
// head meets the body with exactly one boundary loop, its neck (issue 3, section 2).
//
// Filling follows Liepa, "Filling holes in meshes" (SGP 2003):
//   1. Triangulation: the hole's boundary polygon is triangulated over its own vertices by dynamic
//      programming (Barequet-Sharir's minimum-weight triangulation), the weight of a triangulation
//      being, lexicographically, its largest dihedral angle (between two of its triangles, and
//      between a triangle and the mesh face across a boundary edge, so the patch continues the
//      surface around it), then its total area. The programme is O(n^3) time and O(n^2) memory
//      for a loop of n vertices. A loop longer than FillParams::dp_vertices (a reconstruction's
//      crown: ~1,300 vertices) is done in two levels instead: one programme over dp_vertices
//      anchors spaced evenly along the loop, then one over each stretch of rim between two
//      anchors, closed by their chord: O(d^3 + n (n/d)^2) instead of O(n^3). The
//      weight is then minimised per level, not over all triangulations.
//   2. Refinement (FillParams::refine): a patch triangle is split at its centroid while the
//      centroid is farther than sigma / sqrt(2) from each corner, sigma being the mean edge
//      length around the rim interpolated inward, and the patch's edges are swapped Delaunay-like
//      (opposite angles summing past pi): the patch gets the rim's edge density.
//   3. Fairing (with refine): the new vertices solve L(L(v)) = 0 with the uniform umbrella L
//      (a thin-plate surface), the rim and the mesh ring around it held: the patch continues the
//      surface's slope, a dome over a crown rather than a flat lid. One sparse LU solve.
// Without refine no vertices are added: the patch is as coarse as the rim (right for the small
// holes of a scan, a few faces).

#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

#include "booth/config/errors.hpp"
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
class HoleError : public booth::DataError {
 public:
  using booth::DataError::DataError;
};

struct FillParams {
  // Loops with more vertices are refused with a HoleError: a hole that large is no longer a
  // scan's small miss. The appliance raises it for a reconstruction's crown, with refine. >= 3.
  std::size_t max_loop_vertices = 256;
  // Loops up to this size are triangulated by one O(n^3) programme, longer ones in two levels
  // (see above). >= 3.
  std::size_t dp_vertices = 160;
  // Liepa's refinement and fairing (steps 2 and 3 above): adds vertices inside the patch.
  bool refine = false;
  // The refinement stops adding vertices to a loop of n vertices at this many times n (a bound on
  // the memory; a crown reaches 3-5).
  std::size_t max_added_per_rim_vertex = 32;
  // Each patch is checked against itself and the mesh around it (intersect.hpp) and, where it
  // crosses, made again another way: refined and faired as a membrane (L(v) = 0) instead of a
  // thin plate, then (with or without refine) coarse over the rim by Liepa's weight, then by
  // least area. Of patches that all cross, the one crossing least is kept and counted in
  // FillReport::intersections. Off: the first way only, unchecked.
  bool check_intersections = true;
};

struct FillReport {
  std::size_t loops_filled = 0;
  std::size_t faces_added = 0;       // n - 2 for each loop of n vertices (without refine)
  std::size_t vertices_added = 0;    // by the refinement (0 without refine)
  std::size_t largest_loop = 0;      // vertices of the largest loop filled
  double max_dihedral_deg = 0.0;     // the largest dihedral angle of any patch (criterion 1)
  double area_added = 0.0;           // mesh units squared
  std::size_t patches_remade = 0;    // patches the first way made crossing, made another way
  std::size_t patches_crossing = 0;  // patches that cross the mesh whichever way they are made
  std::size_t intersections = 0;     // intersecting face pairs those patches leave
  // The rim vertices of those patches (positions, which a caller's later cut or repair keeps
  // while it renumbers): where the mesh around a hole folds over it (head.cpp opens them wider).
  std::vector<Vec3f> crossing_rims;
};

// Closes each loop with a patch of triangles, oriented like the faces around it; appends the faces
// (and with refine the new vertices, after the existing ones: no index changes). Every loop is
// checked against the cap before any is filled, and a HoleError from a later loop takes back the
// patches of the earlier ones: a call that throws leaves the mesh as it was. The loops must be
// boundary loops of the mesh as boundary_loops() gives them. A diagonal that is already an edge of
// the mesh is never used (it would make that edge non-manifold); a HoleError says when no
// triangulation is left. O(sum min(n, d)^3 + loops * F), plus, with refine, a few passes over the
// new faces and one sparse solve over the new vertices; with check_intersections, an O(F + tests)
// check of each patch (intersect.hpp) and, for a patch that crosses, up to three more ways.
FillReport fill_holes(TriMesh& mesh, std::span<const BoundaryLoop> loops,
                      const FillParams& params = {});

// fill_holes over every boundary loop of the mesh: the result is closed.
FillReport fill_all_holes(TriMesh& mesh, const FillParams& params = {});

}  // namespace booth::core
