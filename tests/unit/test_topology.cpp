// SPDX-License-Identifier: Apache-2.0
// check_topology on small inline meshes whose every count follows from how they are built.

#include <gtest/gtest.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "booth/core/mesh.hpp"
#include "booth/core/topology.hpp"
#include "test_support.hpp"

namespace booth::core {
namespace {

// Points in the z = 0 plane; the faces decide the topology.
TriMesh flat(std::vector<Vec3f> positions, std::vector<Face> faces) {
  TriMesh m;
  m.positions = std::move(positions);
  m.faces = std::move(faces);
  return m;
}

TEST(Topology, Tetrahedron) {
  const TopologyReport r = check_topology(test::tetrahedron());
  EXPECT_EQ(r.vertices, 4u);
  EXPECT_EQ(r.faces, 4u);
  EXPECT_EQ(r.edges, 6u);  // closed: E = 3F / 2
  EXPECT_EQ(r.boundary_edges, 0u);
  EXPECT_EQ(r.boundary_loops, 0u);
  EXPECT_EQ(r.components, 1u);
  EXPECT_TRUE(r.clean());
  EXPECT_EQ(r.summary(), "4 faces, 4 vertices, 6 edges, 1 component, closed; clean");
}

TEST(Topology, Icosphere) {
  // 20 * 4^2 faces, 10 * 4^2 + 2 vertices, genus 0: E = V + F - 2.
  const TopologyReport r = check_topology(test::icosphere(2));
  EXPECT_EQ(r.faces, 320u);
  EXPECT_EQ(r.vertices, 162u);
  EXPECT_EQ(r.edges, 480u);
  EXPECT_EQ(r.boundary_edges, 0u);
  EXPECT_TRUE(r.clean());
}

TEST(Topology, Grid) {
  for (int n : {1, 3, 8}) {
    const auto un = static_cast<std::size_t>(n);
    const TopologyReport r = check_topology(test::grid(n));
    EXPECT_EQ(r.vertices, (un + 1) * (un + 1));
    EXPECT_EQ(r.faces, 2 * un * un);
    // n(n+1) horizontal + n(n+1) vertical + n^2 diagonal edges.
    EXPECT_EQ(r.edges, 2 * un * (un + 1) + un * un);
    EXPECT_EQ(r.boundary_edges, 4 * un);
    EXPECT_EQ(r.boundary_loops, 1u);
    EXPECT_EQ(r.components, 1u);
    EXPECT_TRUE(r.clean()) << r.summary();
  }
  EXPECT_EQ(check_topology(test::grid(3)).summary(),
            "18 faces, 16 vertices, 33 edges, 1 component, 12 boundary edges in 1 loop; clean");
}

TEST(Topology, GridWithAHoleHasTwoLoops) {
  // grid(3) without the two triangles of its centre quad: the outer rim (12 edges) and the hole's
  // rim (4 edges). Faces 8 and 9 are the centre quad (i = j = 1).
  TriMesh m = test::grid(3);
  m.faces.erase(m.faces.begin() + 8, m.faces.begin() + 10);
  const TopologyReport r = check_topology(m);
  EXPECT_EQ(r.boundary_edges, 16u);
  EXPECT_EQ(r.boundary_loops, 2u);
  EXPECT_EQ(r.edges, 32u);  // the centre diagonal went with its faces
  EXPECT_TRUE(r.clean());
}

TEST(Topology, FlippedNeighbour) {
  // Both faces run 0 -> 1 over their shared edge: one of them faces the other way.
  const TopologyReport r =
      check_topology(flat({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}}, {{0, 1, 2}, {0, 1, 3}}));
  EXPECT_EQ(r.inconsistent_edges, 1u);
  EXPECT_EQ(r.edges, 5u);
  EXPECT_EQ(r.boundary_edges, 4u);
  EXPECT_EQ(r.boundary_loops, 1u);
  EXPECT_EQ(r.non_manifold_vertices, 0u);
  EXPECT_FALSE(r.clean());
  // The same pair oriented consistently ({1, 0, 3} runs 1 -> 0) is clean.
  EXPECT_TRUE(
      check_topology(flat({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}}, {{0, 1, 2}, {1, 0, 3}}))
          .clean());
}

TEST(Topology, BowtieVertex) {
  // Two triangles that share only vertex 0: its faces form two fans.
  const TopologyReport r = check_topology(
      flat({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}}, {{0, 1, 2}, {0, 3, 4}}));
  EXPECT_EQ(r.non_manifold_vertices, 1u);
  EXPECT_EQ(r.non_manifold_edges, 0u);
  EXPECT_EQ(r.components, 1u);  // connected over the shared vertex
  EXPECT_EQ(r.boundary_edges, 6u);
  // Each triangle's rim is its own loop (as after splitting vertex 0 into one copy per fan).
  EXPECT_EQ(r.boundary_loops, 2u);
  EXPECT_EQ(r.summary(),
            "2 faces, 5 vertices, 6 edges, 1 component, 6 boundary edges in 2 loops; "
            "1 non-manifold vertex");
}

TEST(Topology, ThreeFacesOnOneEdge) {
  // A fin: faces 0, 1, 2 all on edge (0, 1).
  const TopologyReport r = check_topology(flat(
      {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}}, {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}}));
  EXPECT_EQ(r.non_manifold_edges, 1u);
  EXPECT_EQ(r.edges, 7u);  // the shared edge + two more per face
  EXPECT_EQ(r.boundary_edges, 6u);
  // All three faces are joined through the shared edge, so vertices 0 and 1 each have one fan.
  EXPECT_EQ(r.non_manifold_vertices, 0u);
  EXPECT_EQ(r.inconsistent_edges, 0u);  // orientation is judged on two-face edges only
  EXPECT_FALSE(r.clean());
}

TEST(Topology, DuplicateFaces) {
  TriMesh m = test::tetrahedron();
  m.faces.push_back({1, 2, 0});  // face 0 rotated: same vertex set
  m.faces.push_back({0, 2, 1});  // face 0 reversed: same vertex set
  m.faces.push_back({3, 1, 0});  // face 1 rotated
  const TopologyReport r = check_topology(m);
  EXPECT_EQ(r.duplicate_faces, 3u);
  EXPECT_EQ(r.faces, 7u);
  EXPECT_EQ(r.edges, 6u);
  // Faces per edge: (0,1) 2 + 3 copies = 5, (1,2) and (0,2) 2 + 2 = 4, (0,3) and (1,3) 2 + 1 = 3,
  // (2,3) untouched: every edge but (2,3) is non-manifold.
  EXPECT_EQ(r.non_manifold_edges, 5u);
  EXPECT_EQ(r.degenerate_faces, 0u);
}

TEST(Topology, DegenerateFaces) {
  // Face 1 repeats vertex 0; face 2 has three distinct but collinear vertices (zero area).
  const TopologyReport r = check_topology(
      flat({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}}, {{0, 1, 2}, {0, 0, 1}, {0, 1, 3}}));
  EXPECT_EQ(r.degenerate_faces, 2u);
  EXPECT_EQ(r.duplicate_faces, 0u);
  // The repeated-vertex face has no edges; the collinear one keeps its three.
  EXPECT_EQ(r.edges, 5u);
  EXPECT_EQ(r.summary(),
            "3 faces, 4 vertices, 5 edges, 1 component, 4 boundary edges in 1 loop; "
            "2 degenerate faces, 1 inconsistently oriented edge");
}

TEST(Topology, ComponentsAndUnreferencedVertices) {
  TriMesh m = test::tetrahedron();
  const TriMesh b = test::tetrahedron();
  for (const Vec3f& p : b.positions) {
    m.positions.push_back(p + Vec3f(5, 0, 0));
  }
  for (const Face& f : b.faces) {
    m.faces.push_back({f[0] + 4, f[1] + 4, f[2] + 4});
  }
  m.positions.push_back({9, 9, 9});  // no face uses vertex 8
  const TopologyReport r = check_topology(m);
  EXPECT_EQ(r.components, 2u);
  EXPECT_EQ(r.vertices, 8u);
  EXPECT_EQ(r.edges, 12u);
  EXPECT_TRUE(r.clean());
}

TEST(Topology, EmptyMesh) {
  const TopologyReport r = check_topology(TriMesh{});
  EXPECT_EQ(r.faces, 0u);
  EXPECT_EQ(r.components, 0u);
  EXPECT_EQ(r.summary(), "0 faces, 0 vertices, 0 edges, 0 components, closed; clean");
}

TEST(Topology, RejectsIndicesOutOfRange) {
  TriMesh m = test::tetrahedron();
  m.faces.push_back({0, 1, 4});
  EXPECT_THROW(static_cast<void>(check_topology(m)), std::invalid_argument);
}

}  // namespace
}  // namespace booth::core
