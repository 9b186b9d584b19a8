#pragma once
// Fusion of an aligned head with a body template (issue 3, section 3; the paper's 2.3, eq. 6).
//
// What is built here, and how it differs from the paper's Hc. This is the simplest correct
// version of the improved FCF fusion, a "zipper" between the two bands' inner boundaries:
//   1. F1, F2: the bands next to the head's neck loop and the body's neck hole (the paper's
//      Fig. 5) are removed, by a plane cut `band_width` from each loop or as `band_rings` rings
//      of faces (see FusionParams). Their inner boundaries A (head) and B (body) are the new
//      rims. Where removing a ring would pinch the rim (no longer one simple loop), fewer rings
//      are removed on that side (down to none).
//   2. H1, H2: each rim is parameterised by t in [0, 1): its angle about the body rim's axis
//      (normal through its centroid), made monotonic, or normalised arc length for a rim that
//      does not wind once about that axis; the body's start is its rim vertex nearest in angle
//      to the head's start. For sampling, the rims are Taubin-smoothed (8 lambda|mu passes); a
//      column t has a point A(t), B(t) and the direction dA(t), dB(t) in which each surface
//      leaves its rim (in its tangent plane, away from its faces: where the removed band went).
//   3. Fc: rows r = 1 .. R-1 of N = min(|A|, |B|) columns between the rims, R from the rims' gap
//      over the mean edge length (at most max_rows). A row at l = r L / R (L = |B(t) - A(t)|)
//      has s = 1 - l / L and, as in eq. 6,
//          v = f(s) v1 + (1 - f(s)) v2,  v1 = A(t) + l dA(t),  v2 = B(t) + (L - l) dB(t),
//      each vi the point at that distance on the surface i continued straight across its rim,
//      and f(s) = 3 s^2 - 2 s^3 (a cubic with the end conditions the paper asks of its
//      non-uniform cubic B-spline: f(0) = 0, f(1) = 1, f'(0) = f'(1) = 0), so Fc leaves each rim
//      along that surface's own tangent. Consecutive rows, and the rims with the first and last
//      rows, are joined by a greedy shortest-diagonal zipper (rows of unequal size are fine).
//      On the Igea head onto the MakeHuman template: R = 4, 348 vertices added (0.3% of the
//      head's), no transition edge sharper than 120 degrees.
// Not the paper's Hc: the two bands are not mapped onto a common 2D domain and intersected (no
// edge-crossing vertices); the transition's vertices are the rows above, and its positions on F1
// and F2 are the surfaces' first-order continuations, not points of the removed bands. So there
// is one variant only (no `original|improved` switch). Self-intersections are not checked.
//
// Orientation: the head's rim is walked against its boundary order and the body's with it, so
// every strip face uses each rim edge opposite to the face it meets: the result is oriented
// like the inputs (counter-clockwise seen from outside).

#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

#include "booth/core/holes.hpp"
#include "booth/core/mesh.hpp"

namespace booth::core {

// Bad fusion input (not one loop, not manifold, loops that do not face each other) or a result
// that would not be closed and manifold. what() starts with "fuse: " and names the mesh.
class FusionError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct FusionParams {
  // Width of each band F1, F2, in mesh units (metres in the booth's frame), >= 0: the band is
  // the part of the surface within this distance of its loop's plane, removed by a plane cut
  // parallel to that plane (cut.hpp), so its rim is a clean planar curve. Where that cut is
  // refused (it would cross the surface elsewhere, or leave more than one rim) no band is
  // removed on that side. The default is 5 mm: about half the neck above the cut on a head
  // scaled to the shipped template, and one to two rings of its body's neck.
  double band_width = 0.005;
  // Used when band_width is 0: the band is the faces within this many rings of the loop (0: no
  // band). A ring boundary zig-zags, and the transition's first row then folds along it (on the
  // Igea head, about 120 of 3600 transition edges sharper than 120 degrees at 1 ring, none with
  // the plane cut): prefer band_width.
  std::size_t band_rings = 0;
  // Rows of the transition at most (>= 1; 1: the rims are zipped directly, no vertex added).
  std::size_t max_rows = 4;
};

struct FusionReport {
  // The paper's Table 1: vertices and faces of F1 (head band), F2 (body band), Fc (transition).
  std::size_t f1_vertices = 0, f1_faces = 0;
  std::size_t f2_vertices = 0, f2_faces = 0;
  std::size_t fc_vertices = 0, fc_faces = 0;          // fc_vertices counts the rims' vertices too
  std::size_t head_rings = 0, body_rings = 0;         // rings actually removed on each side
  bool head_band_cut = false, body_band_cut = false;  // band removed by the plane cut
  std::size_t rows = 0;                               // R
  std::size_t vertices_added = 0;                     // (R - 1) N
  std::size_t output_vertices = 0, output_faces = 0;
  double max_gap = 0.0;  // largest L, mesh units
  double fuse_ms = 0.0;
};

struct FusionResult {
  TriMesh mesh;  // head vertices first (in order, band vertices dropped), then body, then Fc
  // One per output vertex: the head's flag for head vertices, 0 for body and transition.
  std::vector<std::uint8_t> flags;
  FusionReport report;
};

// Fuses `head` (whose only boundary loop is `head_loop`) and `body` (whose only boundary loop is
// `body_loop`), both clean 2-manifolds of one component each, already aligned (head.hpp). The
// result is closed, 2-manifold, consistently oriented and one component (checked; FusionError
// otherwise). head_flags is empty or one per head vertex. Throws FusionError for bad input.
// O((V + F) log F).
[[nodiscard]] FusionResult fuse(const TriMesh& head, const BoundaryLoop& head_loop,
                                const TriMesh& body, const BoundaryLoop& body_loop,
                                const FusionParams& params = {},
                                std::span<const std::uint8_t> head_flags = {});

// The blend f(s) = 3 s^2 - 2 s^3 for s clamped to [0, 1].
[[nodiscard]] double fusion_blend(double s);

}  // namespace booth::core
