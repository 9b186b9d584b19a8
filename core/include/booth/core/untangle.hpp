// SPDX-License-Identifier: Apache-2.0
#pragma once
// A last, local repair of self-intersections (issue 3: the fused mesh has none): the faces
// around each intersecting pair are taken away and the hole left is filled again with the
// checked filler (holes.hpp), in rounds, each taking a ring more around what still crosses.
//
// Where it is used: prepare_head (head.hpp) on the prepared head, after the neck cut and the
// filling, where a reconstruction's noisy surface folds over itself or over a hole patch that
// crossed it whichever way it was made; fuse (fusion.hpp) on the transition, where the blend of
// a folded head band crosses itself. The intersections are found by the product's own check
// (intersect.hpp, the pairs CGAL's self_intersections counts).
//
// One round: the faces of every intersecting pair, grown by `rings` rings (faces sharing a
// vertex), are taken away, except faces with a `fixed` vertex (a boundary the caller keeps, the
// neck loop); where that would leave a vertex with two separate gaps in its fan (a pinch, whose
// rim is no simple loop), the rest of its fan goes too; pieces cut off from the largest component
// go too. Each new hole is filled (FillParams, check_intersections on), the vertices no face uses
// dropped, and the region checked again. The round with the fewest pairs is kept: a round that
// crosses more, or a hole the filler refuses, or a pinch at a fixed vertex, ends the repair with
// the best mesh so far.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "booth/core/holes.hpp"
#include "booth/core/mesh.hpp"

namespace booth::core {

struct UntangleParams {
  FillParams fill;        // the refill (check_intersections is on whatever this says)
  int rounds = 6;         // rounds at most, >= 0 (0: only count)
  std::size_t rings = 1;  // rings taken around the pairs in the first round (one more each round)
};

struct UntangleReport {
  std::size_t pairs_before = 0;   // intersecting pairs in the region before the repair
  std::size_t pairs_after = 0;    // and after it (the mesh kept)
  int rounds = 0;                 // rounds made (of the mesh kept)
  std::size_t faces_removed = 0;  // taken away over those rounds
  std::size_t holes_filled = 0;
  std::size_t fill_faces = 0;  // faces the refill added
  // Faces of the region in the output: those of the input region left, then the refill's, which
  // come last (faces keep their order; a region given as the mesh's last faces stays last).
  std::size_t region_faces = 0;
  double ms = 0.0;
  // For each vertex of the input: its index in the output, or UINT32_MAX where it was taken
  // away. Output vertices past those are the refill's own.
  std::vector<std::uint32_t> vertex_map;
};

// Repairs the self-intersections that have a face of `region` (indices into mesh.faces; empty:
// the whole mesh) in them, in place. `fixed` is empty or one per vertex: faces with a nonzero
// vertex are never taken away (every vertex of a boundary the mesh has before the call must be
// fixed, so that the only new boundaries are the holes made here). The mesh must be clean
// (check_topology) and consistently oriented. Throws std::invalid_argument for a `fixed` of the
// wrong size, std::out_of_range for a region face out of range. O(rounds (F + tests + fills)).
UntangleReport untangle(TriMesh& mesh, std::span<const std::uint8_t> fixed,
                        std::span<const std::uint32_t> region, const UntangleParams& params = {});

}  // namespace booth::core
