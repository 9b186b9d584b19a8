// SPDX-License-Identifier: Apache-2.0
#pragma once
// Cutting a mesh by a plane, keeping one side: how a body template loses its head at the neck and
// how a scanned head loses its shoulders (issue 3, sections 1 and 2).
//
// The cut is exact and local. Every vertex gets its signed distance d from the plane. Vertices
// with |d| <= snap * (mean edge length) are moved onto the plane (so no sliver thinner than that
// is made, and a plane through existing vertices and edges uses them); the others are strictly on
// one side. Each edge with one end on each side gets one new vertex where it crosses the plane,
// shared by both of its faces, and each face that has vertices on both sides is split there: its
// part on the kept side is kept, as one triangle or as a quad split along its shorter diagonal,
// in the face's own orientation. Faces wholly on the dropped side go, and so do faces lying in the
// plane (all three vertices on it). Of what is left, the connected components you ask for are
// kept (CutParams::keep), and the vertices no face uses are dropped.
//
// The boundary the cut leaves consists of the new vertices and of vertices on the plane, all
// exactly on it up to float rounding. On a manifold input the kept part is manifold, except where
// the plane passes through a saddle vertex (the section crosses itself there); that, and any
// other defect, is refused with a CutError saying what check_topology found, so a cut either
// gives a clean mesh or nothing. Move such a plane by a small fraction of an edge.
//
// Complexity: O(F log F) (the topology checks); the cut itself is O(V + F).

#include <cstddef>
#include <stdexcept>
#include <vector>

#include "booth/config/errors.hpp"
#include "booth/core/holes.hpp"
#include "booth/core/mesh.hpp"

namespace booth::core {

// The plane through `point` with normal `normal` (any length but 0). The normal points from the
// part that is kept to the part that is dropped: it is the outward normal of the hole the cut
// leaves (LoopShape::normal of the new loop). To keep a body and drop its head, it points up.
struct Plane {
  Vec3d point = Vec3d::Zero();
  Vec3d normal = Vec3d::UnitY();
};

enum class KeepPart {
  kLargest,  // the connected component (over shared vertices) with the most faces
  kNearest,  // the component with the vertex nearest to CutParams::near
  kAll,      // every component on the kept side
};

struct CutParams {
  KeepPart keep = KeepPart::kLargest;
  Vec3d near = Vec3d::Zero();  // for kNearest, in mesh units
  // Vertices closer to the plane than snap * mean edge length move onto it, in [0, 0.1]. The
  // default moves a vertex by at most 1/10,000 of an edge: invisible, and it keeps new triangles
  // from being thinner than that.
  double snap = 1e-4;
  // Refuse a result whose boundary has not exactly one loop on the plane. Off, any number is
  // accepted (and reported).
  bool require_one_loop = true;
};

struct CutReport {
  std::size_t input_faces = 0;
  std::size_t input_vertices = 0;
  std::size_t output_faces = 0;
  std::size_t output_vertices = 0;
  std::size_t faces_split = 0;       // faces with vertices on both sides
  std::size_t vertices_added = 0;    // at edge crossings (before dropping components)
  std::size_t vertices_snapped = 0;  // moved onto the plane (0 < |d| <= snap * edge)
  std::size_t components_found = 0;  // on the kept side
  std::size_t components_dropped = 0;
  std::size_t loops_on_plane = 0;  // loops of the result with an edge on the plane
  std::size_t other_loops = 0;     // the result's other loops: holes the input had
  BoundaryLoop loop;               // the (first) loop on the plane, as boundary_loops gives it
  double max_loop_distance = 0.0;  // largest |d| of its vertices (float rounding only)
};

// A cut that cannot give what was asked for. what() says which cut and why, for example
// "cut: plane through (0, 6, 0) with normal (0, 1, 0): the kept part has 3 boundary loops on the
// plane, expected 1 (the plane crosses the mesh in 3 places: move or tilt it)".
class CutError : public booth::DataError {
 public:
  using booth::DataError::DataError;
};

// Cuts `mesh` in place. The input must be manifold and consistently oriented (check_topology's
// clean()), closed or not: holes it has stay and are reported as other_loops. Throws CutError for a
// zero or non-finite normal, a snap out of range, a non-manifold input, a plane that misses the
// mesh (every vertex on one side: nothing to cut, or nothing to keep), a result that is not clean,
// and (with require_one_loop) a result with no loop or several loops on the plane. On a throw the
// mesh is unchanged.
CutReport cut_by_plane(TriMesh& mesh, const Plane& plane, const CutParams& params = {});

// The narrowest cross-section of a mesh perpendicular to `up` within a window of heights: the
// neck is the section of least perimeter between the shoulders and the jaw.
struct SectionSearch {
  Vec3d up = Vec3d::UnitY();  // any length but 0
  double height = 0.0;        // centre of the window: the plane {x : x . up/|up| = height}
  double search = 0.0;        // half-width of the window, >= 0; 0 takes `height` as it is
  // Heights sampled across the window before refining, >= 3; 0 chooses one every quarter of the
  // mean edge length (at least 33, at most 401).
  std::size_t samples = 0;
};

struct SectionFit {
  Plane plane;             // through the section's centroid, normal = up: the part above is dropped
  double height = 0.0;     // along up/|up|
  double perimeter = 0.0;  // of the whole section at that height (all its curves), mesh units
  std::size_t curves = 0;  // closed curves of that section (1 for a neck; more: arms too)
  std::size_t samples = 0;
  double window_min = 0.0;  // the window searched, clipped to the mesh's extent along up
  double window_max = 0.0;
};

// Samples the section perimeter across [height - search, height + search] (clipped to the mesh),
// takes the smallest and refines it by golden-section search between its neighbouring samples.
// The section's perimeter is that of all its curves, so at a height where arms are cut too it is
// the sum (and cut_by_plane will then refuse the several loops). Throws CutError for a zero
// normal, a negative search, or a window that misses the mesh. O(samples * F).
[[nodiscard]] SectionFit fit_narrowest_section(const TriMesh& mesh, const SectionSearch& search);

// One closed curve of a mesh's section by a plane (plane_section).
struct SectionCurve {
  double perimeter = 0.0;  // mesh units
  // Area enclosed, projected along the plane's normal (exact: the curve lies in the plane),
  // mesh units squared, >= 0.
  double area = 0.0;
  Vec3d centroid = Vec3d::Zero();  // of the curve's segments, weighted by length
  std::size_t segments = 0;        // faces crossed
  bool closed = true;              // false: the curve runs into a hole of the mesh (its ends)
  // 4 pi area / perimeter^2: 1 for a circle, 0.785 for a square, towards 0 for a curve that
  // zig-zags (noise adds perimeter, not area). 0 for a curve with no perimeter.
  [[nodiscard]] double roundness() const;
};

// The curves in which the plane crosses the mesh, largest area first (a vertex exactly on the
// plane counts as on the side its normal points to, so every face crossed gives one segment; on
// a closed manifold each curve is closed; a curve that runs into a hole is counted as it is, with
// closed = false, and its area is then not meaningful). Throws CutError for a zero or non-finite
// normal or point. O(F) plus the crossed faces.
[[nodiscard]] std::vector<SectionCurve> plane_section(const TriMesh& mesh, const Plane& plane);

}  // namespace booth::core
