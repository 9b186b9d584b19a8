// SPDX-License-Identifier: Apache-2.0
#pragma once
// Preprocessing of a raw scan, the paper's section 2.1: fragment removal by depth-first search over
// the mesh graph, repair of faces the later stages cannot take, and Gaussian-weighted Laplace
// smoothing (the paper's equation 1 with Gauss weights).

#include <cstddef>
#include <cstdint>
#include <vector>

#include "booth/core/mesh.hpp"

namespace booth::core {

struct FragmentParams {
  // Keep every component whose face count is at least this share of all faces, in [0, 1].
  // 0 keeps only the largest component (the paper's rule). The largest is always kept.
  double keep_share = 0.0;
};

struct FragmentReport {
  std::size_t components_found = 0;
  std::size_t components_removed = 0;
  std::size_t faces_removed = 0;
  std::size_t vertices_removed = 0;
};

// Connected components over shared vertices by an iterative depth-first search (explicit stack, no
// recursion limit). Removes the small components and the vertices no face uses, order-preserving.
// O(V + F).
FragmentReport remove_fragments(TriMesh& mesh, const FragmentParams& params = {});

struct RepairReport {
  std::size_t degenerate_faces_removed = 0;     // a repeated vertex or zero area
  std::size_t duplicate_faces_removed = 0;      // same vertex set as an earlier face (either order)
  std::size_t non_manifold_faces_removed = 0;   // faces beyond the second on an edge
  std::size_t non_manifold_vertices_split = 0;  // extra vertex copies made for extra fans
};

// Drops degenerate and duplicate faces, drops faces that make an edge non-manifold (third and
// later faces of an edge, keeping the first two in file order), then splits every non-manifold
// vertex (one whose faces form several fans) into one copy per fan. After it, check_topology
// reports no non-manifold edge or vertex and no duplicate or degenerate face. O(F log F).
RepairReport repair(TriMesh& mesh);

struct SmoothParams {
  int iterations = 3;  // >= 0
  // Gauss kernel width in mesh units: a neighbour at distance d weighs exp(-d^2 / (2 sigma^2)).
  // 0 means "the mean edge length" (computed once, before the first iteration).
  double sigma = 0.0;
  double lambda = 0.5;  // step towards the weighted centroid, in (0, 1]
  // Taubin's lambda/mu: after each lambda step a mu step (mu < -lambda) counters shrinkage.
  bool taubin = false;
  double mu = -0.53;
  bool hold_boundary = true;  // boundary vertices do not move
};

struct SmoothReport {
  int iterations = 0;
  double sigma = 0.0;              // the sigma used, in mesh units
  double mean_displacement = 0.0;  // mean distance each vertex moved overall, in mesh units
  double max_displacement = 0.0;
};

// Gaussian-weighted Laplace smoothing: each vertex moves by lambda towards the Gauss-weighted mean
// of its one-ring neighbours (Jacobi update). O(iterations * F).
SmoothReport smooth(TriMesh& mesh, const SmoothParams& params = {});

struct CleanParams {
  FragmentParams fragments;
  SmoothParams smoothing;
};

struct CleanReport {
  FragmentReport fragments;
  RepairReport repair;
  SmoothReport smoothing;
  std::size_t input_faces = 0;
  std::size_t output_faces = 0;
};

// The whole preprocessing chain: repair, remove_fragments, smooth.
CleanReport clean(TriMesh& mesh, const CleanParams& params = {});

}  // namespace booth::core
