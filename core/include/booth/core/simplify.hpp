// SPDX-License-Identifier: Apache-2.0
#pragma once
// Feature-preserving edge-collapse simplification, the paper's section 2.2 and Algorithm 1.
//
// Cost of collapsing the halfedge u -> v (u removed, v kept), made scale-invariant:
//
//   E(u->v) = curvature_weight * Ec  +  Es / A0  +  Eb / A0
//
//   Ec = (l/h1 + l/h2)(1 - n1.n2)            equation 2; l = |v - u|, h_i the distance of the
//   edge's
//                                            opposite vertex i from the edge line, n_i the normals
//                                            of the edge's two faces. Dimensionless already.
//   Es = sum_t Q_t,  Q_t = l_t * theta_t       equations 3-4, over the faces t around u that
//        l_t = (A_t + A_T)/2,                  survive the collapse: A_t the face's area before,
//        theta_t = 1 - n_t.n_T                 A_T after u moves to v, n_t/n_T the normals.
//   Eb = area of the triangle (w, u, v)        for a boundary collapse only (w is u's other
//   boundary
//                                            neighbour): the area the boundary outline loses. The
//                                            paper has no boundary term; without one a flat
//                                            border's corners would collapse for free.
//   A0 = the mean face area of the input, so Es/A0 and Eb/A0 are dimensionless: the same mesh
//        scaled by any factor gives the same costs and the same collapse sequence.
//
// Both directions of an edge are evaluated and the cheaper legal one is kept. Preserved regions
// (Algorithm 1): an edge with an endpoint whose preserve weight a >= 0 costs
//
//   (rand() + a) * Ebar  +  (1 + a)^2 * E
//
// where Ebar is the mean cost of the non-preserved edges at the start, a the larger of the two
// endpoints' weights, E the edge's own cost above, and rand() in [0, 1) a hash of (seed, edge's
// vertex ids): the same seed gives the same result byte for byte, whatever the order of
// evaluation. The paper's cost is the first term alone; the second keeps the region simplifying in
// cost order once the rest of the mesh costs more than a * Ebar (see simplify.cpp for the numbers).
//
// Order (Order::kBatched, the default): the candidates, every edge at its cheaper legal cost, are
// sorted once; a pass walks them in cost order and collapses each one whose cost is current (no
// endpoint changed since it was costed), up to a limit: kPassSlack (1.5) times the cost of the
// candidate as far down the list as faces are still to be removed. A candidate that a collapse of
// the pass made stale waits; after the pass every edge at a changed vertex is re-costed (so
// costs are always exact when an edge is collapsed), sorted and merged back into the list. This
// is the independent-set ordering of meshoptimizer and of "multiple choice" decimation with the
// paper's cost: each pass spreads its collapses over the mesh. On the head scan it gives 9-11%
// less RMS error than the one-at-a-time order at 80-98% (bench_simplify, rows booth and
// booth-greedy), at 1.9 times the direction costs (every stale edge is re-costed, where
// the greedy order re-costs one only when it reaches the top).
//
// Order::kGreedy: a binary heap of edge costs with lazy invalidation (each vertex carries a
// version; an entry whose endpoints changed since it was costed is re-costed when it reaches the
// top). After every collapse the kept vertex's new and illegal edges are costed at once. Faster;
// a stale entry waits in the heap at its old cost, so the order is not exactly the cost order.
//
// Both orders cache each direction's cost per halfedge: a direction depends on the fan of the
// vertex it removes alone, so while that vertex is unchanged the other end's change re-costs
// only its own direction.
//
// Legality of a collapse u -> v: the link condition (u and v share exactly the neighbours opposite
// the edge), no tetrahedron collapse, no face normal turning by more than max_normal_change_deg, no
// new degenerate face; a boundary vertex is removed only along a boundary edge, an interior edge
// joining two boundary vertices is never collapsed (no new boundary or pinch), and a vertex flagged
// as locked (a seam, such as the neck loop the fusion joins) is never removed, so a locked boundary
// loop stays exactly as it is. So the output has no non-manifold edge, no duplicate face and no
// boundary the input did not have.
//
// Fixed memory: the working set (halfedge arrays, per-vertex data, the heap) is sized from the
// input and allocated before the first collapse; the collapse loop allocates nothing (the heap,
// the sorted list and the re-cost list hold at most one entry per edge). working_set_bytes() says
// how much it needs.
//
// Complexity: O(V + F) memory. Time: the greedy order O(F log F); the batched order O(F log F) for
// the sorts and re-costs plus one sweep of the list per pass (10-20 passes on the head scan at
// 80-98%; the number depends on the mesh).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>

#include "booth/config/errors.hpp"
#include "booth/core/colour.hpp"
#include "booth/core/mesh.hpp"

namespace booth::core {

// The input would not fit the memory budget; what() says how much it needs and the budget.
class MemoryBudgetError : public booth::BudgetError {
 public:
  using booth::BudgetError::BudgetError;
};

enum class Placement {
  kHalfedge,  // the kept vertex stays where it is: the paper's method
  kQuadric,   // after the paper's cost chose the edge, the kept vertex moves to the point that
              // minimises the summed plane distances (Garland-Heckbert quadrics) of the faces
              // around both endpoints, along the directions those planes constrain (a truncated
              // pseudo-inverse: on a flat or cylindrical patch it moves onto the planes, not along
              // them), when that moves no face normal beyond the limit
  kCandidates,  // the paper's cost chooses the position too: each interior edge is costed at
                // three candidates, either endpoint (the halfedge collapses) and the point both
                // ends would move to (the quadric minimiser near the midpoint, within one edge
                // length of it; Es then sums over both fans), and the cheapest legal one is taken.
                // Lindstrom-Turk orders by the error at the placed point; this is the paper's
                // cost at it. A border or locked endpoint stays where it is (halfedge only).
};

// The order of the collapses (see the top of this file).
enum class Order {
  kBatched,  // passes over the candidates sorted by cost; stale ones re-costed after each pass
  kGreedy,   // one collapse at a time from a heap, stale edges re-costed when they reach the top
};

struct SimplifyParams {
  // Target: stop when the face count is at most target_faces. Exactly one of target_faces and rate
  // must be set; rate in [0, 1) removes that share of the faces (the paper's simplification rate).
  std::optional<std::size_t> target_faces;
  std::optional<double> rate;

  // Weight of Ec against Es/A0. The benchmark (tests/bench/bench_simplify --sweep) chose the
  // default: on the head scan the whole-mesh RMS rises with the weight (geometric mean over 80-98%,
  // batched order: 1.000 at 0, 1.010 at 0.02, 1.038 at 0.1, 1.116 at 0.3, 1.298 at 1; the greedy
  // order's sweep gave 1.00 / 1.01 / 1.06 / 1.15 / 1.40), so Ec is kept small; at 0.02 it still
  // breaks ties between flat-area collapses in favour of the flatter edge and guards slivers.
  double curvature_weight = 0.02;
  double max_normal_change_deg = 60.0;  // (0, 180]
  Placement placement = Placement::kHalfedge;
  Order order = Order::kBatched;

  // Per-vertex Algorithm 1 constant a (see masks.hpp), empty for none; else one per vertex.
  std::span<const float> preserve;
  // Per-vertex lock flags (non-zero: never removed), empty for none; else one per vertex.
  std::span<const std::uint8_t> locked;
  // Per-vertex colour (colour.hpp), empty for none; else one per vertex. With colours, removing
  // u toward v also costs colour_weight * (u's share of its fan's area / A0) * (dE76(u, v) / 10)^2:
  // the kept vertex's colour then covers where u's was, so collapses across a colour edge (lips,
  // eyes, brows, hairline) wait. Placement::kCandidates then offers no third candidate (the moved
  // vertex would keep one end's colour at a point between them). colour_weight >= 0, finite; 0
  // ignores the colours. The default was chosen with bench_colour_simplify (tests/bench/README.md,
  // "The simplifier's colour term").
  std::span<const Rgb8> colours;
  double colour_weight = 0.003;
  std::uint64_t seed = 0x5eed;

  // Refuse, before any work, an input whose working set exceeds this; 0 for no limit.
  std::size_t memory_budget_bytes = 0;
};

struct SimplifyReport {
  std::size_t input_faces = 0;
  std::size_t output_faces = 0;
  std::size_t input_vertices = 0;
  std::size_t output_vertices = 0;
  std::size_t target_faces = 0;
  std::size_t collapses = 0;
  std::size_t passes = 0;                 // Order::kBatched: passes over the candidates
  bool stopped_early = false;             // no legal collapse was left before the target
  double max_cost = 0.0;                  // the largest cost collapsed (dimensionless, see above)
  double mean_cost_start = 0.0;           // Ebar: mean cost of the non-preserved edges at the start
  std::size_t preserved_vertices_in = 0;  // vertices with a >= 0 in the input
  std::size_t preserved_vertices_kept = 0;  // of those, how many the output still has
  std::size_t working_set_bytes = 0;
  double simplify_ms = 0.0;  // the collapse loop alone (costing included)
  double setup_ms = 0.0;     // building the working set
};

// Bytes the working set needs for a mesh of this size (the figure the budget is checked against).
[[nodiscard]] std::size_t working_set_bytes(std::size_t vertices, std::size_t faces);

// Simplifies `mesh` in place. The input must be a 2-manifold triangle mesh (possibly with boundary)
// without duplicate or degenerate faces (core::repair makes one). Throws std::invalid_argument
// naming the reason for a non-manifold input, a bad target or mismatched preserve/locked sizes, and
// MemoryBudgetError when the working set exceeds the budget. Vertex order is kept (removed vertices
// are dropped, the rest keep their relative order).
SimplifyReport simplify(TriMesh& mesh, const SimplifyParams& params);

}  // namespace booth::core
