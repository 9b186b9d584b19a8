// SPDX-License-Identifier: Apache-2.0
// The preprocessing chain (paper section 2.1): fragment removal, repair and Gauss-weighted Laplace
// smoothing, on small inline meshes whose expected counts follow from how they are built.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "booth/core/clean.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/topology.hpp"
#include "test_support.hpp"

namespace booth::core {
namespace {

// Appends b to a, its indices shifted past a's vertices, and b moved by `offset`.
TriMesh merged(TriMesh a, const TriMesh& b, const Vec3f& offset) {
  const auto base = static_cast<std::uint32_t>(a.positions.size());
  for (const Vec3f& p : b.positions) {
    a.positions.push_back(p + offset);
  }
  for (const Face& f : b.faces) {
    a.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
  }
  return a;
}

// A strip of `quads` unit squares along x, two triangles each: 2 * quads faces, 2 * (quads + 1)
// vertices, one component whose face graph is a chain 2 * quads long.
TriMesh strip(std::uint32_t quads) {
  TriMesh m;
  for (std::uint32_t i = 0; i <= quads; ++i) {
    m.positions.emplace_back(static_cast<float>(i), 0.0f, 0.0f);  // 2i: bottom
    m.positions.emplace_back(static_cast<float>(i), 1.0f, 0.0f);  // 2i + 1: top
  }
  for (std::uint32_t i = 0; i < quads; ++i) {
    const std::uint32_t b0 = 2 * i, t0 = 2 * i + 1, b1 = 2 * i + 2, t1 = 2 * i + 3;
    m.faces.push_back({b0, b1, t0});
    m.faces.push_back({b1, t1, t0});
  }
  return m;
}

// The state repair() promises: no non-manifold edge or vertex, no duplicate or degenerate face.
void expect_repaired(const TriMesh& m) {
  const TopologyReport t = check_topology(m);
  EXPECT_EQ(t.non_manifold_edges, 0u) << t.summary();
  EXPECT_EQ(t.non_manifold_vertices, 0u) << t.summary();
  EXPECT_EQ(t.duplicate_faces, 0u) << t.summary();
  EXPECT_EQ(t.degenerate_faces, 0u) << t.summary();
}

std::vector<double> radii(const TriMesh& m) {
  std::vector<double> r;
  for (const Vec3f& p : m.positions) {
    r.push_back(p.cast<double>().norm());
  }
  return r;
}

double mean(const std::vector<double>& xs) {
  double s = 0.0;
  for (double x : xs) {
    s += x;
  }
  return s / static_cast<double>(xs.size());
}

double stddev(const std::vector<double>& xs) {
  const double mu = mean(xs);
  double s = 0.0;
  for (double x : xs) {
    s += (x - mu) * (x - mu);
  }
  return std::sqrt(s / static_cast<double>(xs.size()));
}

// A unit icosphere whose radii are pushed in and out by up to 3 %, by a fixed pattern.
TriMesh noisy_sphere(int levels) {
  TriMesh m = test::icosphere(levels);
  for (std::size_t v = 0; v < m.positions.size(); ++v) {
    const auto bump = static_cast<float>(static_cast<int>((v * 7919u) % 7u) - 3) * 0.01f;
    m.positions[v] *= 1.0f + bump;
  }
  return m;
}

bool on_grid_boundary(const Vec3f& p) {
  return p.x() == 0.0f || p.x() == 1.0f || p.y() == 0.0f || p.y() == 1.0f;
}

// ---- remove_fragments -------------------------------------------------------------------------

TEST(RemoveFragments, DropsAFarTetrahedronKeepsTheSphere) {
  // icosphere(2): 320 faces, 162 vertices; the tetrahedron: 4 faces, 4 vertices.
  const TriMesh sphere = test::icosphere(2);
  TriMesh m = merged(sphere, test::tetrahedron(), Vec3f(10, 0, 0));
  const FragmentReport r = remove_fragments(m);
  EXPECT_EQ(r.components_found, 2u);
  EXPECT_EQ(r.components_removed, 1u);
  EXPECT_EQ(r.faces_removed, 4u);
  EXPECT_EQ(r.vertices_removed, 4u);
  EXPECT_EQ(m.face_count(), 320u);
  EXPECT_EQ(m.vertex_count(), 162u);
  EXPECT_EQ(m.positions, sphere.positions);  // the kept vertices keep their order
  EXPECT_EQ(m.faces, sphere.faces);
}

TEST(RemoveFragments, KeepsTheLargestWhenItComesLast) {
  TriMesh m = merged(test::tetrahedron(), test::icosphere(1), Vec3f(10, 0, 0));
  const FragmentReport r = remove_fragments(m);
  EXPECT_EQ(r.components_removed, 1u);
  EXPECT_EQ(m.face_count(), 80u);  // icosphere(1): 20 * 4 faces
  EXPECT_EQ(m.vertex_count(), 42u);
  EXPECT_EQ(m.faces, test::icosphere(1).faces);  // renumbered from 4 back to 0
}

TEST(RemoveFragments, KeepShareKeepsComponentsAboveIt) {
  // icosphere(0) has 20 faces, the tetrahedron 4: the small one holds 4 / 24 = 0.167 of all faces.
  const TriMesh both = merged(test::icosphere(0), test::tetrahedron(), Vec3f(10, 0, 0));
  TriMesh m = both;
  FragmentReport r = remove_fragments(m, {.keep_share = 0.15});
  EXPECT_EQ(r.components_found, 2u);
  EXPECT_EQ(r.components_removed, 0u);
  EXPECT_EQ(m.face_count(), 24u);
  EXPECT_EQ(m.vertex_count(), 16u);

  m = both;
  r = remove_fragments(m, {.keep_share = 0.2});
  EXPECT_EQ(r.components_removed, 1u);
  EXPECT_EQ(m.face_count(), 20u);

  m = both;
  r = remove_fragments(m, {.keep_share = 1.0});  // nothing reaches 100 %, the largest stays
  EXPECT_EQ(r.components_removed, 1u);
  EXPECT_EQ(m.face_count(), 20u);
}

TEST(RemoveFragments, LongChainDoesNotOverflowTheStack) {
  // 100,000 quads: a 200,000-face component whose depth-first search is 200,000 deep.
  TriMesh m = merged(strip(100'000), test::tetrahedron(), Vec3f(0, 0, 10));
  const FragmentReport r = remove_fragments(m);
  EXPECT_EQ(r.components_found, 2u);
  EXPECT_EQ(r.components_removed, 1u);
  EXPECT_EQ(m.face_count(), 200'000u);
  EXPECT_EQ(m.vertex_count(), 200'002u);
}

TEST(RemoveFragments, DropsUnreferencedVerticesInOrder) {
  TriMesh m = test::tetrahedron();
  m.positions.insert(m.positions.begin() + 2, Vec3f(5, 5, 5));  // an orphan at index 2
  for (Face& f : m.faces) {
    for (std::uint32_t& v : f) {
      v = v >= 2 ? v + 1 : v;
    }
  }
  const FragmentReport r = remove_fragments(m);
  EXPECT_EQ(r.components_found, 1u);
  EXPECT_EQ(r.components_removed, 0u);
  EXPECT_EQ(r.vertices_removed, 1u);
  EXPECT_EQ(m.positions, test::tetrahedron().positions);
  EXPECT_EQ(m.faces, test::tetrahedron().faces);
}

TEST(RemoveFragments, EmptyMeshHasNoComponents) {
  TriMesh m;
  const FragmentReport r = remove_fragments(m);
  EXPECT_EQ(r.components_found, 0u);
  EXPECT_EQ(r.components_removed, 0u);
}

TEST(RemoveFragments, RejectsAKeepShareOutsideZeroOne) {
  TriMesh m = test::tetrahedron();
  try {
    remove_fragments(m, {.keep_share = 1.5});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("keep_share = 1.5"), std::string::npos) << e.what();
  }
  EXPECT_THROW(remove_fragments(m, {.keep_share = -0.1}), std::invalid_argument);
  EXPECT_THROW(remove_fragments(m, {.keep_share = std::nan("")}), std::invalid_argument);
}

TEST(RemoveFragments, RejectsAnOutOfRangeIndex) {
  TriMesh m = test::tetrahedron();
  m.faces.push_back({0, 1, 9});
  EXPECT_THROW(remove_fragments(m), std::invalid_argument);
}

// ---- repair -----------------------------------------------------------------------------------

TEST(Repair, CleanMeshIsUntouched) {
  TriMesh m = test::icosphere(1);
  const RepairReport r = repair(m);
  EXPECT_EQ(r.degenerate_faces_removed + r.duplicate_faces_removed + r.non_manifold_faces_removed +
                r.non_manifold_vertices_split,
            0u);
  EXPECT_EQ(m.faces, test::icosphere(1).faces);
  EXPECT_EQ(m.positions, test::icosphere(1).positions);
}

TEST(Repair, DropsDegenerateFaces) {
  TriMesh m = test::tetrahedron();
  m.positions.emplace_back(2, 0, 0);  // 4, 5, 6: on one line
  m.positions.emplace_back(3, 0, 0);
  m.positions.emplace_back(4, 0, 0);
  m.positions.emplace_back(1, 1, 1);  // 7: on top of vertex 0
  m.faces.push_back({0, 0, 1});       // a repeated index
  m.faces.push_back({4, 5, 6});       // collinear: zero area
  m.faces.push_back({0, 7, 1});       // two coincident corners: zero area
  const RepairReport r = repair(m);
  EXPECT_EQ(r.degenerate_faces_removed, 3u);
  EXPECT_EQ(r.duplicate_faces_removed, 0u);
  EXPECT_EQ(r.non_manifold_faces_removed, 0u);
  EXPECT_EQ(m.faces, test::tetrahedron().faces);
  EXPECT_EQ(m.vertex_count(), 8u);  // repair keeps indices stable; remove_fragments drops orphans
  expect_repaired(m);
}

TEST(Repair, DropsDuplicatesInAnyOrder) {
  TriMesh m = test::tetrahedron();
  m.faces.push_back({0, 1, 2});  // the first face again
  m.faces.push_back({2, 1, 0});  // reversed
  m.faces.push_back({1, 2, 0});  // rotated
  m.faces.push_back({3, 1, 0});  // the second face {0, 3, 1}, reversed
  const RepairReport r = repair(m);
  EXPECT_EQ(r.duplicate_faces_removed, 4u);
  EXPECT_EQ(r.degenerate_faces_removed, 0u);
  EXPECT_EQ(r.non_manifold_faces_removed, 0u);
  EXPECT_EQ(m.faces, test::tetrahedron().faces);  // the first of each set, in file order
  expect_repaired(m);
}

TEST(Repair, KeepsTheFirstTwoFacesOfAnEdge) {
  // Four faces on edge 0-1: A, B are kept, the later C, D dropped.
  TriMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  m.faces = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}, {1, 0, 5}};
  const RepairReport r = repair(m);
  EXPECT_EQ(r.non_manifold_faces_removed, 2u);
  EXPECT_EQ(m.faces, (std::vector<Face>{{0, 1, 2}, {1, 0, 3}}));
  expect_repaired(m);
}

TEST(Repair, ADroppedFaceDoesNotCountOnItsOtherEdges) {
  // C = {0, 1, 4} is the third face on edge 0-1 and goes. D and E share edge 1-4 with C, but
  // without C that edge has two faces, so both stay. Vertex 1 is then a bowtie: fan {A, B} across
  // edge 0-1 and fan {D, E} across edge 1-4, so D and E get a copy of vertex 1, appended as 7.
  TriMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {2, 0, 1}, {2, 1, 1}, {2, -1, 1}};
  m.faces = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}, {1, 4, 5}, {4, 1, 6}};
  const RepairReport r = repair(m);
  EXPECT_EQ(r.non_manifold_faces_removed, 1u);
  EXPECT_EQ(r.non_manifold_vertices_split, 1u);
  EXPECT_EQ(m.faces, (std::vector<Face>{{0, 1, 2}, {1, 0, 3}, {7, 4, 5}, {4, 7, 6}}));
  ASSERT_EQ(m.vertex_count(), 8u);
  EXPECT_EQ(m.positions[7], m.positions[1]);
  expect_repaired(m);
}

TEST(Repair, SplitsABowtieVertexInTwo) {
  // Two triangles that touch only at vertex 0: two fans there. The second fan gets vertex 5.
  TriMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}};
  m.faces = {{0, 1, 2}, {0, 3, 4}};
  ASSERT_EQ(check_topology(m).non_manifold_vertices, 1u);
  ASSERT_EQ(check_topology(m).non_manifold_vertices, 1u);
  const RepairReport r = repair(m);
  EXPECT_EQ(r.non_manifold_vertices_split, 1u);
  EXPECT_EQ(m.faces, (std::vector<Face>{{0, 1, 2}, {5, 3, 4}}));
  ASSERT_EQ(m.vertex_count(), 6u);
  EXPECT_EQ(m.positions[5], m.positions[0]);
  expect_repaired(m);
}

TEST(Repair, SplitsThreeConesMeetingAtAnApex) {
  // Three closed tetrahedra sharing vertex 0 only: three fans at vertex 0, so two copies.
  TriMesh m = test::tetrahedron();
  for (int c = 1; c < 3; ++c) {
    const auto base = static_cast<std::uint32_t>(m.positions.size());
    const Vec3f shift(0, 0, 4.0f * static_cast<float>(c));
    for (std::uint32_t v = 1; v < 4; ++v) {
      m.positions.push_back(m.positions[v] + shift);
    }
    auto id = [base](std::uint32_t v) { return v == 0 ? 0u : base + v - 1; };
    for (const Face& f : test::tetrahedron().faces) {
      m.faces.push_back({id(f[0]), id(f[1]), id(f[2])});
    }
  }
  ASSERT_EQ(check_topology(m).non_manifold_vertices, 1u);
  const RepairReport r = repair(m);
  EXPECT_EQ(r.non_manifold_vertices_split, 2u);
  EXPECT_EQ(m.vertex_count(), 12u);  // 10 + 2 copies
  expect_repaired(m);
}

// ---- smooth -----------------------------------------------------------------------------------

TEST(Smooth, ReducesTheSpreadOfRadiiOnANoisySphere) {
  TriMesh m = noisy_sphere(3);
  const double before = stddev(radii(m));
  const SmoothReport r = smooth(m, {.iterations = 5});
  const double after = stddev(radii(m));
  EXPECT_EQ(r.iterations, 5);
  EXPECT_GT(r.mean_displacement, 0.0);
  EXPECT_GE(r.max_displacement, r.mean_displacement);
  EXPECT_LT(after, 0.5 * before) << "radius spread " << before << " -> " << after;
}

TEST(Smooth, FlatGridStaysFlatAndHeldBoundaryDoesNotMove) {
  // A 10 x 10 grid with its interior vertices pushed sideways in the plane: smoothing pulls them
  // back, every weighted mean of z = 0 points is z = 0, and the boundary loop is held.
  TriMesh input = test::grid(10);
  for (std::size_t v = 0; v < input.positions.size(); ++v) {
    Vec3f& p = input.positions[v];
    if (!on_grid_boundary(p)) {
      p.x() += (v % 2 == 0 ? 0.03f : -0.03f);
    }
  }
  TriMesh m = input;
  const SmoothReport r = smooth(m, {.iterations = 4});
  EXPECT_GT(r.mean_displacement, 0.0);
  std::size_t boundary = 0;
  for (std::size_t v = 0; v < m.positions.size(); ++v) {
    EXPECT_EQ(m.positions[v].z(), 0.0f) << "vertex " << v;
    if (on_grid_boundary(input.positions[v])) {
      ++boundary;
      EXPECT_EQ(m.positions[v], input.positions[v]) << "boundary vertex " << v << " moved";
    }
  }
  EXPECT_EQ(boundary, 40u);  // the grid's boundary loop has 4n vertices

  m = input;
  smooth(m, {.iterations = 4, .hold_boundary = false});
  double boundary_moved = 0.0;
  for (std::size_t v = 0; v < m.positions.size(); ++v) {
    EXPECT_EQ(m.positions[v].z(), 0.0f) << "vertex " << v;
    if (on_grid_boundary(input.positions[v])) {
      boundary_moved += (m.positions[v] - input.positions[v]).norm();
    }
  }
  EXPECT_GT(boundary_moved, 0.0);  // free, the corners pull inwards
}

TEST(Smooth, TaubinShrinksASphereLessThanLaplace) {
  const TriMesh sphere = test::icosphere(3);
  TriMesh laplace = sphere;
  smooth(laplace, {.iterations = 10, .lambda = 0.5});
  TriMesh taubin = sphere;
  smooth(taubin, {.iterations = 10, .lambda = 0.5, .taubin = true, .mu = -0.53});
  const double laplace_shrink = 1.0 - mean(radii(laplace));
  const double taubin_shrink = std::abs(1.0 - mean(radii(taubin)));
  EXPECT_GT(laplace_shrink, 0.0);
  EXPECT_LT(taubin_shrink, 0.25 * laplace_shrink)
      << "Laplace shrank by " << laplace_shrink << ", Taubin by " << taubin_shrink;
}

TEST(Smooth, DefaultSigmaIsTheMeanEdgeLength) {
  TriMesh m = noisy_sphere(2);
  const double expected = mean_edge_length(m);  // of the input, before any iteration
  EXPECT_DOUBLE_EQ(smooth(m).sigma, expected);
  EXPECT_DOUBLE_EQ(smooth(m, {.sigma = 0.25}).sigma, 0.25);
}

TEST(Smooth, ZeroIterationsChangesNothing) {
  TriMesh m = noisy_sphere(2);
  const TriMesh before = m;
  const SmoothReport r = smooth(m, {.iterations = 0});
  EXPECT_EQ(m.positions, before.positions);
  EXPECT_EQ(m.faces, before.faces);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(r.mean_displacement, 0.0);
  EXPECT_EQ(r.max_displacement, 0.0);
}

TEST(Smooth, ATinySigmaIsStillFinite) {
  // exp(-d^2 / 2 sigma^2) underflows to 0 for every neighbour at sigma = 1e-30; the step must
  // still be well-defined (it moves towards the nearest neighbours).
  TriMesh m = noisy_sphere(2);
  smooth(m, {.iterations = 2, .sigma = 1e-30});
  for (const Vec3f& p : m.positions) {
    EXPECT_TRUE(p.allFinite());
  }
}

TEST(Smooth, RejectsBadParameters) {
  auto message = [](const SmoothParams& p) -> std::string {
    TriMesh m = test::tetrahedron();
    try {
      smooth(m, p);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "no exception";
  };
  EXPECT_NE(message({.iterations = -1}).find("iterations = -1"), std::string::npos);
  EXPECT_NE(message({.lambda = 0.0}).find("lambda = 0"), std::string::npos);
  EXPECT_NE(message({.lambda = 1.5}).find("lambda = 1.5"), std::string::npos);
  EXPECT_NE(message({.sigma = -1.0}).find("sigma = -1"), std::string::npos);
  EXPECT_NE(message({.lambda = 0.5, .taubin = true, .mu = -0.4}).find("mu = -0.4"),
            std::string::npos);
  EXPECT_EQ(message({.lambda = 0.5, .taubin = false, .mu = -0.4}), "no exception");  // unused
  EXPECT_NE(message({.sigma = std::nan("")}).find("sigma = nan"), std::string::npos);
}

// ---- clean ------------------------------------------------------------------------------------

TEST(Clean, RunsRepairFragmentsAndSmoothing) {
  // icosphere(2) with a duplicate of its first face, plus a far tetrahedron.
  TriMesh m = merged(test::icosphere(2), test::tetrahedron(), Vec3f(10, 0, 0));
  m.faces.push_back(m.faces.front());
  const CleanReport r = clean(m);
  EXPECT_EQ(r.input_faces, 325u);
  EXPECT_EQ(r.repair.duplicate_faces_removed, 1u);
  EXPECT_EQ(r.fragments.components_found, 2u);
  EXPECT_EQ(r.fragments.components_removed, 1u);
  EXPECT_EQ(r.fragments.faces_removed, 4u);
  EXPECT_EQ(r.output_faces, 320u);
  EXPECT_EQ(m.vertex_count(), 162u);
  EXPECT_EQ(r.smoothing.iterations, 3);
  EXPECT_GT(r.smoothing.mean_displacement, 0.0);
}

TEST(Clean, BadParametersLeaveTheMeshUntouched) {
  TriMesh m = merged(test::icosphere(1), test::tetrahedron(), Vec3f(10, 0, 0));
  const TriMesh before = m;
  CleanParams p;
  p.smoothing.lambda = 2.0;
  EXPECT_THROW(clean(m, p), std::invalid_argument);
  EXPECT_EQ(m.positions, before.positions);
  EXPECT_EQ(m.faces, before.faces);
}

}  // namespace
}  // namespace booth::core
