// SPDX-License-Identifier: Apache-2.0
#pragma once
// Topology checks shared by the cleaner, the simplifier, the fusion, the tests and the benchmarks.

#include <cstddef>
#include <string>

#include "booth/core/mesh.hpp"

namespace booth::core {

struct TopologyReport {
  std::size_t vertices = 0;  // referenced vertices
  std::size_t faces = 0;
  std::size_t edges = 0;                  // undirected edges
  std::size_t boundary_edges = 0;         // edges with exactly one face
  std::size_t non_manifold_edges = 0;     // edges with three or more faces
  std::size_t non_manifold_vertices = 0;  // vertices whose faces form more than one fan
  std::size_t duplicate_faces = 0;        // faces with the same vertex set as an earlier face
  std::size_t degenerate_faces = 0;       // faces that repeat a vertex or have zero area
  std::size_t inconsistent_edges = 0;     // interior edges whose two faces disagree in orientation
  std::size_t components = 0;             // connected components over shared vertices
  std::size_t boundary_loops = 0;

  // True when the mesh is a 2-manifold (possibly with boundary), consistently oriented, with no
  // duplicate or degenerate face.
  [[nodiscard]] bool clean() const {
    return non_manifold_edges == 0 && non_manifold_vertices == 0 && duplicate_faces == 0 &&
           degenerate_faces == 0 && inconsistent_edges == 0;
  }
  [[nodiscard]] std::string summary() const;
};

// O(F log F). Faces must reference valid vertices (as read_mesh guarantees).
[[nodiscard]] TopologyReport check_topology(const TriMesh& mesh);

}  // namespace booth::core
