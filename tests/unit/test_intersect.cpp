// SPDX-License-Identifier: Apache-2.0
// Self-intersections of a part of a mesh (core/intersect.hpp): small cases whose answer is plain
// from the picture, the three kinds of pair (no common vertex, one, an edge), and a closed sphere
// before and after one of its vertices is pushed through it; the local repair (core/untangle.hpp)
// of that sphere.

#include <gtest/gtest.h>

#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "booth/core/intersect.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/topology.hpp"
#include "booth/core/untangle.hpp"
#include "test_support.hpp"

namespace booth {
namespace {

using core::TriMesh;

std::vector<std::uint32_t> all_faces(const TriMesh& m) {
  std::vector<std::uint32_t> f(m.face_count());
  std::iota(f.begin(), f.end(), 0u);
  return f;
}

// Triangle 0 in z = 0 around the origin; triangle 1 in the plane x = 0.2 from z = -1 to 1, so it
// pierces triangle 0 (both edges of it that cross z = 0 do so inside triangle 0); moved to x = 5
// it misses.
TEST(Intersect, CrossingTrianglesWithNoCommonVertex) {
  TriMesh m;
  m.positions = {{-1, -1, 0},   {1, -1, 0},      {0, 1, 0},
                 {0.2f, 0, -1}, {0.2f, 0.3f, 1}, {0.2f, -0.3f, 1}};
  m.faces = {{0, 1, 2}, {3, 4, 5}};
  core::IntersectionReport r = core::self_intersections(m, std::vector<std::uint32_t>{0});
  EXPECT_EQ(r.pairs, 1u);
  EXPECT_EQ(r.faces_checked, 1u);
  EXPECT_EQ(r.neighbours, 1u);
  EXPECT_EQ(core::self_intersections(m, all_faces(m)).pairs, 1u);  // the pair counted once
  for (std::size_t v = 3; v < 6; ++v) m.positions[v].x() = 5.0f;
  EXPECT_EQ(core::self_intersections(m, all_faces(m)).pairs, 0u);
}

// Two triangles sharing vertex 0: a fan's neighbours meet only there; one turned so that its far
// edge passes through the other (x = 0.5, from z = -1 to 1 under the first's interior) does cross.
TEST(Intersect, TrianglesWithOneCommonVertex) {
  TriMesh m;
  m.positions = {{0, 0, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0.2f}, {-1, -1, 0.2f}};
  m.faces = {{0, 1, 2}, {0, 3, 4}};
  EXPECT_EQ(core::self_intersections(m, all_faces(m)).pairs, 0u);
  m.positions[3] = {0.5f, 0, -1};
  m.positions[4] = {0.5f, 0.1f, 1};
  EXPECT_EQ(core::self_intersections(m, all_faces(m)).pairs, 1u);
}

// Two triangles on the edge 0-1: open like a book, they meet only along it; folded flat onto each
// other (the far vertices on the same side, in one plane) they overlap.
TEST(Intersect, TrianglesOnACommonEdgeOnlyWhenFolded) {
  TriMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0.5f, 1, 0}, {0.5f, -1, 0.3f}};
  m.faces = {{0, 1, 2}, {1, 0, 3}};
  EXPECT_EQ(core::self_intersections(m, all_faces(m)).pairs, 0u);
  m.positions[3] = {0.4f, 0.8f, 0};
  EXPECT_EQ(core::self_intersections(m, all_faces(m)).pairs, 1u);
}

// The icosphere (level 3, 1,280 faces) has none. One vertex pushed from (its place) to the other
// side of the sphere drags its six faces through the far wall: they cross faces there.
TEST(Intersect, ASpherePushedThroughItself) {
  TriMesh s = test::icosphere(3);
  const core::IntersectionReport clean = core::self_intersections(s, all_faces(s));
  EXPECT_EQ(clean.pairs, 0u);
  EXPECT_EQ(clean.faces_checked, 1280u);
  EXPECT_GT(clean.tests, 1280u);
  s.positions[0] = -1.5f * s.positions[0];
  EXPECT_GT(core::self_intersections(s, all_faces(s)).pairs, 0u);
  // Only the far wall asked about: still found (against the dragged faces, its neighbours).
  std::vector<std::uint32_t> far;
  for (std::uint32_t f = 0; f < s.face_count(); ++f) {
    const core::Face& t = s.faces[f];
    if (t[0] != 0 && t[1] != 0 && t[2] != 0 && s.positions[t[0]].dot(s.positions[0]) > 0.5f) {
      far.push_back(f);
    }
  }
  ASSERT_FALSE(far.empty());
  EXPECT_GT(core::self_intersections(s, far).pairs, 0u);
  EXPECT_THROW((void)core::self_intersections(s, std::vector<std::uint32_t>{99999}),
               std::out_of_range);
  EXPECT_EQ(core::self_intersections(s, std::vector<std::uint32_t>{}).pairs, 0u);
}

// The pushed sphere repaired: the dragged fan and the far wall it crosses go (with a ring around
// them) and the two holes are filled again, so the sphere is closed, clean, one piece and free of
// intersections, with the one vertex that went through it gone. The pairs found are reported,
// and the pair list has them (each once, the smaller face first).
TEST(Untangle, ASpherePushedThroughItselfIsRepaired) {
  TriMesh s = test::icosphere(3);
  s.positions[0] = -1.5f * s.positions[0];
  const core::IntersectionReport x = core::self_intersections(s, all_faces(s));
  ASSERT_GT(x.pairs, 0u);
  ASSERT_EQ(x.found.size(), x.pairs);
  for (const auto& pair : x.found) EXPECT_LT(pair[0], pair[1]);
  const core::Vec3f pushed = s.positions[0];
  const core::UntangleReport r = core::untangle(s, {}, {});
  EXPECT_EQ(r.pairs_before, x.pairs);
  EXPECT_EQ(r.pairs_after, 0u);
  EXPECT_GE(r.rounds, 1);
  EXPECT_GE(r.holes_filled, 2u);  // one where the fan was, one in the far wall
  EXPECT_GT(r.faces_removed, 6u);
  EXPECT_EQ(core::self_intersections(s, all_faces(s)).pairs, 0u);
  const core::TopologyReport topo = core::check_topology(s);
  EXPECT_TRUE(topo.clean()) << topo.summary();
  EXPECT_EQ(topo.boundary_edges, 0u);
  EXPECT_EQ(topo.components, 1u);
  EXPECT_EQ(s.face_count(), 2 * s.vertex_count() - 4);  // Euler: still a sphere
  EXPECT_EQ(r.vertex_map[0], UINT32_MAX);               // the vertex pushed through is gone
  for (const core::Vec3f& p : s.positions) EXPECT_NE(p, pushed);
  ASSERT_EQ(r.vertex_map.size(), 642u);
}

// Faces with a fixed vertex stay; a clean mesh is left as it is; bad arguments are named.
TEST(Untangle, FixedFacesStayAndACleanMeshIsLeftAlone) {
  TriMesh s = test::icosphere(2);
  const TriMesh before = s;
  const core::UntangleReport r = core::untangle(s, {}, {});
  EXPECT_EQ(r.pairs_before, 0u);
  EXPECT_EQ(r.rounds, 0);
  EXPECT_EQ(s.faces, before.faces);
  EXPECT_EQ(s.positions, before.positions);
  // Every vertex fixed: nothing can be taken away, the pushed sphere stays as it is.
  s.positions[0] = -1.5f * s.positions[0];
  const TriMesh pushed = s;
  const std::vector<std::uint8_t> fixed(s.vertex_count(), 1);
  const core::UntangleReport f = core::untangle(s, fixed, {});
  EXPECT_GT(f.pairs_before, 0u);
  EXPECT_EQ(f.pairs_after, f.pairs_before);
  EXPECT_EQ(f.rounds, 0);
  EXPECT_EQ(s.faces, pushed.faces);
  EXPECT_THROW((void)core::untangle(s, std::vector<std::uint8_t>(3, 0), {}), std::invalid_argument);
  EXPECT_THROW((void)core::untangle(s, {}, std::vector<std::uint32_t>{99999}), std::out_of_range);
}

}  // namespace
}  // namespace booth
