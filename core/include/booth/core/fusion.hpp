// SPDX-License-Identifier: Apache-2.0
#pragma once
// Fusion of an aligned head with a body template: the FCF fusion of the paper's 2.3 (eq. 6), in
// Kanai's original form and in the paper's improved form (issue 3, section 3).
//
// The steps, as in the paper's Fig. 5:
//   1. F1, F2: the fusion regions are bands next to the head's neck loop and the body's neck
//      hole, the faces within `band_width` of the loop along the edges (or `band_rings` rings).
//      Each band must be an annulus (one piece, two boundary loops: the loop and an inner rim A on
//      the head, B on the body, no edge across one of its boundaries); where a band is not, fewer
//      (then more) rings are tried.
//   2. H1, H2: each band is mapped onto the strip S = [angle, 2 pi periodic] x [y], its rim at
//      one side and its loop at the other, by Floater's mean value mapping (a Tutte embedding
//      with mean value weights, solved as two sparse linear systems): the angle is fixed on both
//      boundaries (the angle about the body hole's axis, made strictly monotonic) and carried
//      across the band as a harmonic one-form (so it winds once around), y is harmonic with
//      y = 0 on A and y = 1 + e on the head's loop (H1), y = -e on the body's hole and y = 1 on B
//      (H2), e = 0.05: the two maps overlap on [0, 1] and their boundaries never coincide.
//      Why this map and not "arc length x normalised distance": a distance field over a zig-zag
//      band folds (two vertices at the same place of S), and the overlay below needs an embedding;
//      a Tutte map onto a strip with straight, monotonically parameterised sides is one (every
//      triangle keeps its orientation; fuse() checks it and refuses a band that folds).
//   3. Hc, the merge, in two variants (FusionVariant):
//      - kOriginal (Kanai et al. 1999): the overlay of H1 and H2 over y in [0, 1]: every vertex of
//        both, plus a new vertex at every crossing of an H1 edge with an H2 edge, each cell (a
//        convex polygon, the intersection of two triangles) fanned into triangles. Crossings on
//        A and B split the kept faces along the rims (fans), so the mesh stays conforming.
//      - kImproved: the paper says only that its transition needs far fewer vertices (Table 1,
//        about half); it does not say how. Here: H1 is kept below the middle line y = 1/2 and H2
//        above it, so the transition inherits the head band's vertices on the head's side and the
//        body band's on the body's side, and the only new vertices are those where the edges of
//        either cross the middle line (the two rows of crossings merged into one seam). No kept
//        face is split: A and B stay as they are.
//   4. Fc: each vertex of Hc has a position v1 on F1 and v2 on F2 (its own, or the point of S
//      located in the other map, barycentric in the triangle that holds it), and by eq. 6
//          v = f(s) v1 + (1 - f(s)) v2,   s = 1 - l / L = 1 - y,
//      f the non-uniform cubic B-spline fusion_blend(): at A (y = 0) v = v1, at B v = v2, and
//      f' = 0 at both ends, so Fc leaves each rim along its own surface.
// The result is checked to be closed, 2-manifold, consistently oriented and one piece
// (FusionError otherwise). Where no band of the head or the body is an annulus that maps without
// folding (seen on the replay's heads while their neck cut joined the rims of holes to the neck
// loop, which prepare_head now fills first: head.hpp), the booth's earlier zipper fuses instead
// and FusionReport::fallback says why. The seam is checked for self-intersections (intersect.hpp:
// Fc's faces against each other and their neighbourhood) and the count reported, not refused: a
// head's own band may bring some (a reconstruction's faired hole patches); where any cross, the
// seam is repaired locally (FusionParams::untangle_rounds) and what is left reported. Orientation:
// H1 and H2 must have the same orientation in S, which is what "the loops face each other" means;
// Hc's faces take it, so the result is oriented like the inputs.

#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "booth/config/errors.hpp"
#include "booth/core/holes.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/untangle.hpp"

namespace booth::core {

// Bad fusion input (not one loop, not manifold, loops that do not face each other, a band that
// is no annulus) or a result that would not be closed and manifold. what() starts with "fuse: "
// and names the mesh.
class FusionError : public booth::InputError {
 public:
  using booth::InputError::InputError;
};

enum class FusionVariant {
  kOriginal,  // Kanai's overlay: all vertices of both bands and all edge crossings
  kImproved,  // the head's band below the middle, the body's above: crossings on one seam only
};

// "original" or "improved".
[[nodiscard]] const char* to_string(FusionVariant v);
// Parses "original" / "improved"; throws FusionError naming the text otherwise.
[[nodiscard]] FusionVariant parse_fusion_variant(const std::string& text);

struct FusionParams {
  FusionVariant variant = FusionVariant::kImproved;
  // When > 0: the band is the faces with a vertex closer than this to its loop along the edges
  // (Dijkstra), in mesh units (metres in the booth), at least one ring. The default, 3 cm, is
  // about 14 rings of a 20,000-face head scaled onto the MakeHuman template and 4 of the
  // template's neck: wide enough that the blend bends across A and B no more than the inputs
  // do there (on that pair 39 degrees at most, the inputs 42; at 1 cm it is 90, at 2 rings 108).
  double band_width = 0.03;
  // Used when band_width is 0: each band is the faces within this many rings of its loop, >= 1.
  std::size_t band_rings = 2;
  // Where the seam self-intersects, the faces around each crossing pair are taken away and the
  // hole filled again (untangle.hpp: refined, checked), up to this many rounds; 0: only counted.
  int untangle_rounds = 6;
};

struct FusionReport {
  FusionVariant variant = FusionVariant::kImproved;
  // The paper's Table 1: vertices and faces of F1 (head band), F2 (body band), Fc (transition,
  // with its boundary vertices on A and B).
  std::size_t f1_vertices = 0, f1_faces = 0;
  std::size_t f2_vertices = 0, f2_faces = 0;
  std::size_t fc_vertices = 0, fc_faces = 0;
  std::size_t head_rings = 0, body_rings = 0;      // rings the bands actually have
  std::size_t inherited_f1 = 0, inherited_f2 = 0;  // Fc vertices that are F1's, F2's vertices
  std::size_t vertices_added = 0;    // new vertices at edge crossings (the rest of fc_vertices)
  std::size_t rim_faces_split = 0;   // kept faces along A and B split at crossings (original)
  std::ptrdiff_t vertex_change = 0;  // output vertices - (head + body vertices)
  std::size_t output_vertices = 0, output_faces = 0;
  // Largest angle between the normals of the two faces across a rim edge (A or B): after the
  // fusion, and in the inputs between the kept face and the band face (the surface's own).
  double rim_angle_deg = 0.0, input_rim_angle_deg = 0.0;
  double fuse_ms = 0.0;  // including the seam check
  // Face pairs that intersect (intersect.hpp) with a face of the transition (Fc: the last
  // fc_faces faces of the output, in either path) in one of them, and the check's time.
  // After the seam's repair where untangle_rounds > 0 (then fc_faces, output_vertices and
  // output_faces are the repaired mesh's: the refill's faces count as Fc's; the Table 1 columns
  // above stay the fusion's own).
  std::size_t seam_intersections = 0;
  double seam_check_ms = 0.0;
  // The seam's repair: pairs_before is the fusion's own count (vertex_map left empty).
  UntangleReport untangle;
  // Empty, or why the FCF fusion was not possible and the zipper (fusion_zipper.cpp: plane cuts
  // 5 mm from both loops, up to 4 rows of eq. 6 zipped to the rims) fused the meshes instead.
  std::string fallback;
};

struct FusionResult {
  TriMesh mesh;  // head's kept vertices first (in order), then the body's, then Fc's own
  // One per output vertex: the head's flag for head vertices (also those of F1 kept in Fc), 0
  // for body and new vertices.
  std::vector<std::uint8_t> flags;
  FusionReport report;
};

// Fuses `head` (whose only boundary loop is `head_loop`) and `body` (whose only boundary loop is
// `body_loop`), both clean 2-manifolds of one component each, already aligned (head.hpp): the
// loops about the same place, facing each other. head_flags is empty or one per head vertex.
// Throws FusionError for bad input and for a result that is not closed, clean and one piece.
// O((V + F) log F) plus the sparse solves over the bands and, for kOriginal, the overlay
// O(F1 + F2 + crossings).
[[nodiscard]] FusionResult fuse(const TriMesh& head, const BoundaryLoop& head_loop,
                                const TriMesh& body, const BoundaryLoop& body_loop,
                                const FusionParams& params = {},
                                std::span<const std::uint8_t> head_flags = {});

// The fusion control function f(s) of eq. 6: the clamped non-uniform cubic B-spline with knots
// (0, 0, 0, 0, 1/2, 1, 1, 1, 1) and control values (0, 0, 1/2, 1, 1), for s clamped to [0, 1]:
// f(0) = 0, f(1) = 1, f'(0) = f'(1) = 0, monotonic, f(1 - s) = 1 - f(s). These control values
// are the Bezier form (0, 0, 1, 1) with the knot 1/2 inserted, so f is the cubic 3 s^2 - 2 s^3
// (the tests check it against that): the one cubic with those end conditions.
[[nodiscard]] double fusion_blend(double s);

}  // namespace booth::core
