// SPDX-License-Identifier: Apache-2.0
// Boundary loops, their measures, and Liepa-style hole filling (core/holes.hpp), plus head
// preparation (core/head.hpp: cut at the neck, fill the rest; the Igea head's is in
// test_body_template.cpp, before its alignment). Expected counts follow from how each mesh is
// built: a hole of n boundary vertices takes n - 2 triangles.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include "booth/core/head.hpp"
#include "booth/core/holes.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/topology.hpp"
#include "test_support.hpp"

namespace booth {
namespace {

using core::BoundaryLoop;
using core::HoleError;
using core::TriMesh;
using core::Vec3d;

constexpr double kPi = std::numbers::pi;

// Removes the faces whose indices are listed.
void remove_faces(TriMesh& m, std::vector<std::size_t> which) {
  std::sort(which.rbegin(), which.rend());
  for (const std::size_t f : which) m.faces.erase(m.faces.begin() + static_cast<long>(f));
}

// The faces around vertex v.
std::vector<std::size_t> fan(const TriMesh& m, std::uint32_t v) {
  std::vector<std::size_t> out;
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    if (std::find(m.faces[f].begin(), m.faces[f].end(), v) != m.faces[f].end()) out.push_back(f);
  }
  return out;
}

// A flat annulus in z = 0 facing +z: an inner ring of n vertices at radius 1 and an outer one at
// radius 2, joined by 2n triangles. Its inner hole is the regular n-gon of area (n/2) sin(2 pi/n).
TriMesh annulus(int n) {
  TriMesh m;
  for (int ring = 1; ring <= 2; ++ring) {
    for (int i = 0; i < n; ++i) {
      const double t = 2.0 * kPi * i / n;
      m.positions.emplace_back(static_cast<float>(ring * std::cos(t)),
                               static_cast<float>(ring * std::sin(t)), 0.0f);
    }
  }
  auto in = [n](int i) { return static_cast<std::uint32_t>(i % n); };
  auto out = [n](int i) { return static_cast<std::uint32_t>(n + i % n); };
  for (int i = 0; i < n; ++i) {
    m.faces.push_back({in(i), out(i), out(i + 1)});
    m.faces.push_back({in(i), out(i + 1), in(i + 1)});
  }
  return m;
}

// ---------------------------------------------------------------------------------------------
// Loops and their shape.

// The 3 x 3 grid's rim, from vertex 0 along the faces' direction: counter-clockwise seen from +z.
// The disc that would close it is the grid's back: its normal is -z.
TEST(BoundaryLoops, GridRimInFaceOrder) {
  const TriMesh g = test::grid(3);
  const std::vector<BoundaryLoop> loops = core::boundary_loops(g);
  ASSERT_EQ(loops.size(), 1u);
  EXPECT_EQ(loops[0].vertices,
            (std::vector<std::uint32_t>{0, 1, 2, 3, 7, 11, 15, 14, 13, 12, 8, 4}));
  const core::LoopShape s = core::measure_loop(g, loops[0]);
  EXPECT_NEAR(s.perimeter, 4.0, 1e-6);
  EXPECT_NEAR(s.area, 1.0, 1e-6);
  EXPECT_NEAR(s.radius, std::sqrt(1.0 / kPi), 1e-6);
  EXPECT_NEAR((s.centroid - Vec3d(0.5, 0.5, 0)).norm(), 0.0, 1e-6);
  EXPECT_NEAR(s.normal.z(), -1.0, 1e-9);
  EXPECT_EQ(s.vertices, 12u);
}

TEST(BoundaryLoops, ClosedMeshHasNone) {
  EXPECT_TRUE(core::boundary_loops(test::icosphere(1)).empty());
}

TEST(BoundaryLoops, PinchIsAnError) {
  TriMesh bowtie;
  bowtie.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}};
  bowtie.faces = {{0, 1, 2}, {0, 3, 4}};
  try {
    (void)core::boundary_loops(bowtie);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "the mesh's boundary: vertex 0 starts two boundary edges (a pinch: a "
                 "non-manifold vertex; `booth clean` splits it)");
  }
}

// ---------------------------------------------------------------------------------------------
// Filling.

// The level-2 icosphere (320 faces) with three holes: one face (3-loop, 1 patch face), two faces
// sharing an edge (4-loop, 2), and the 6 faces around a valence-6 vertex (6-loop, 4). Filled, it
// is closed and clean again with 320 - 9 + 7 faces, and a sphere (V - E + F = 2 over the
// vertices still used: the fan's centre vertex is left unused).
TEST(FillHoles, SphereWithHolesIsClosedAgain) {
  TriMesh m = test::icosphere(2);
  // The south pole (0, -1, 0): the midpoint of icosahedron vertices 2 and 3, so valence 6, and far
  // from faces 0 and 3 (in icosahedron face {0, 11, 5}, y >= 0) and 300 (in face {8, 6, 7}).
  std::uint32_t centre = 0;
  for (std::uint32_t v = 0; v < m.positions.size(); ++v) {
    if (m.positions[v].y() < m.positions[centre].y()) centre = v;
  }
  ASSERT_NEAR(m.positions[centre].y(), -1.0f, 1e-6f);
  std::vector<std::size_t> gone = fan(m, centre);
  ASSERT_EQ(gone.size(), 6u);
  std::vector<std::size_t> all = gone;
  for (const std::size_t f : {std::size_t{0}, std::size_t{3}, std::size_t{300}}) {
    for (const std::uint32_t v : m.faces[f]) ASSERT_NE(v, centre);
    all.push_back(f);
  }
  remove_faces(m, all);
  const std::vector<BoundaryLoop> loops = core::boundary_loops(m);
  std::vector<std::size_t> sizes;
  for (const BoundaryLoop& l : loops) sizes.push_back(l.vertices.size());
  std::sort(sizes.begin(), sizes.end());
  ASSERT_EQ(sizes, (std::vector<std::size_t>{3, 4, 6}));

  const core::FillReport r = core::fill_all_holes(m);
  EXPECT_EQ(r.loops_filled, 3u);
  EXPECT_EQ(r.faces_added, 1u + 2u + 4u);
  EXPECT_EQ(r.largest_loop, 6u);
  EXPECT_EQ(m.face_count(), 320u - 9u + 7u);
  const core::TopologyReport t = core::check_topology(m);
  EXPECT_TRUE(t.clean()) << t.summary();
  EXPECT_EQ(t.boundary_edges, 0u);
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(static_cast<long>(t.vertices) - static_cast<long>(t.edges) + static_cast<long>(t.faces),
            2);
  EXPECT_LT(r.max_dihedral_deg, 30.0);  // the patches continue the sphere
}

// Faces 0 and 3 above are, by icosphere()'s construction, the corner triangle (f0, a, c) and the
// middle triangle (a, b, c) of the first level-1 face: they share the edge a-c.
TEST(FillHoles, TheTwoFacesAboveShareAnEdge) {
  const TriMesh m = test::icosphere(2);
  int shared = 0;
  for (const std::uint32_t v : m.faces[0]) {
    shared += std::count(m.faces[3].begin(), m.faces[3].end(), v) > 0 ? 1 : 0;
  }
  EXPECT_EQ(shared, 2);
}

// A 2 x 2-cell hole in the 6 x 6 unit grid: its 8 rim vertices include collinear triples (no
// degenerate triangle may be made of them); any triangulation of a planar hole over its vertices
// covers exactly its area, (2/6)^2, and gives the grid its whole area back.
TEST(FillHoles, PlanarHoleAreaIsTheHolesArea) {
  TriMesh g = test::grid(6);
  std::vector<std::size_t> cells;
  for (int j = 2; j < 4; ++j) {
    for (int i = 2; i < 4; ++i) {
      cells.push_back(static_cast<std::size_t>(2 * (j * 6 + i)));
      cells.push_back(static_cast<std::size_t>(2 * (j * 6 + i) + 1));
    }
  }
  remove_faces(g, cells);
  std::vector<BoundaryLoop> loops = core::boundary_loops(g);
  ASSERT_EQ(loops.size(), 2u);
  const auto inner = std::find_if(loops.begin(), loops.end(),
                                  [](const BoundaryLoop& l) { return l.vertices.size() == 8; });
  ASSERT_NE(inner, loops.end());
  const core::LoopShape shape = core::measure_loop(g, *inner);
  EXPECT_NEAR(shape.area, 1.0 / 9.0, 1e-7);
  EXPECT_NEAR(shape.normal.z(), 1.0, 1e-9);  // a hole in a +z sheet: its cap faces +z

  const core::FillReport r = core::fill_holes(g, std::vector<BoundaryLoop>{*inner});
  EXPECT_EQ(r.faces_added, 6u);
  EXPECT_NEAR(r.area_added, 1.0 / 9.0, 1e-7);
  EXPECT_NEAR(core::surface_area(g), 1.0, 1e-6);
  EXPECT_NEAR(r.max_dihedral_deg, 0.0, 1e-3);
  const core::TopologyReport t = core::check_topology(g);
  EXPECT_TRUE(t.clean()) << t.summary();
  EXPECT_EQ(t.boundary_loops, 1u);
}

// A large convex hole (the annulus's inner 128-gon): n - 2 faces, the polygon's area. Its time is
// recorded (fill_128_ms), not bounded: timing is for the benchmarks, not the unit tests.
TEST(FillHoles, LargeConvexHole) {
  constexpr int n = 128;
  TriMesh m = annulus(n);
  std::vector<BoundaryLoop> loops = core::boundary_loops(m);
  ASSERT_EQ(loops.size(), 2u);
  const BoundaryLoop inner = loops[0].vertices.front() == 0 ? loops[0] : loops[1];
  ASSERT_EQ(inner.vertices.size(), static_cast<std::size_t>(n));
  const auto t0 = std::chrono::steady_clock::now();
  const core::FillReport r = core::fill_holes(m, std::vector<BoundaryLoop>{inner});
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.faces_added, static_cast<std::size_t>(n - 2));
  EXPECT_NEAR(r.area_added, 0.5 * n * std::sin(2.0 * kPi / n), 1e-5);
  EXPECT_TRUE(core::check_topology(m).clean());
  RecordProperty("fill_128_ms", std::to_string(ms));
}

// A square of two triangles (0, 1, 2), (0, 2, 3) filled from behind: the diagonal 0-2 is taken, so
// the patch must use 1-3. The result is a closed, flat, two-sided pillow with no non-manifold edge.
TEST(FillHoles, NeverReusesAnExistingEdge) {
  TriMesh sq;
  sq.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  sq.faces = {{0, 1, 2}, {0, 2, 3}};
  const core::FillReport r = core::fill_all_holes(sq);
  EXPECT_EQ(r.faces_added, 2u);
  ASSERT_EQ(sq.face_count(), 4u);
  for (std::size_t f = 2; f < 4; ++f) {
    const core::Face& t = sq.faces[f];
    EXPECT_TRUE(std::count(t.begin(), t.end(), 1u) == 1 && std::count(t.begin(), t.end(), 3u) == 1);
  }
  const core::TopologyReport t = core::check_topology(sq);
  EXPECT_TRUE(t.clean()) << t.summary();
  EXPECT_EQ(t.boundary_edges, 0u);
  EXPECT_NEAR(r.max_dihedral_deg, 180.0, 1e-3);
}

TEST(FillHoles, LoopOverTheCapIsRefusedAndTheMeshKept) {
  TriMesh g = test::grid(6);  // its rim: 24 vertices from vertex 0
  const TriMesh before = g;
  core::FillParams params;
  params.max_loop_vertices = 10;
  try {
    (void)core::fill_all_holes(g, params);
    FAIL() << "no error";
  } catch (const HoleError& e) {
    EXPECT_STREQ(e.what(),
                 "fill_holes: loop of 24 vertices from vertex 0: larger than the cap of 10 "
                 "vertices (max_loop_vertices): not a small hole; the O(n^3) filling is refused");
  }
  EXPECT_EQ(g.faces, before.faces);
}

TEST(FillHoles, LoneTriangleCannotBeFilled) {
  TriMesh t;
  t.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  t.faces = {{0, 1, 2}};
  try {
    (void)core::fill_all_holes(t);
    FAIL() << "no error";
  } catch (const HoleError& e) {
    EXPECT_STREQ(e.what(),
                 "fill_holes: loop of 3 vertices from vertex 0: its three edges are one face's; "
                 "the patch would duplicate that face");
  }
  EXPECT_EQ(t.face_count(), 1u);
}

// ---------------------------------------------------------------------------------------------
// Head preparation.

// A sphere with a small hole near its top, cut near its bottom: the neck loop stays, the hole is
// filled (before the cut: the cut sees no other loop), so exactly one boundary loop is left, the
// neck.
TEST(PrepareHead, CutsAtTheNeckAndFillsTheRest) {
  TriMesh head = test::icosphere(3);
  // A hole at the top: the faces around the vertex nearest +y.
  std::uint32_t top = 0;
  for (std::uint32_t v = 0; v < head.positions.size(); ++v) {
    if (head.positions[v].y() > head.positions[top].y()) top = v;
  }
  remove_faces(head, fan(head, top));
  const core::Aabb box = core::bounding_box(head);  // the top vertex is no longer used
  const core::Plane neck = core::head_neck_plane(head, 0.15);
  EXPECT_NEAR(neck.point.y(), box.min.y() + 0.15 * (box.max.y() - box.min.y()), 1e-6);
  const core::PrepareReport r = core::prepare_head(head, neck);
  EXPECT_EQ(r.cut.loops_on_plane, 1u);
  EXPECT_EQ(r.cut.other_loops, 0u);
  EXPECT_EQ(r.fill.loops_filled, 1u);
  EXPECT_EQ(r.sections_tried, 1u);
  EXPECT_EQ(r.neck_shift, 0.0);
  const core::TopologyReport t = core::check_topology(head);
  EXPECT_TRUE(t.clean()) << t.summary();
  EXPECT_EQ(t.boundary_loops, 1u);
  EXPECT_EQ(r.neck.vertices, core::boundary_loops(head).front().vertices);
  EXPECT_LT(r.neck_shape.normal.y(), -0.999);
  EXPECT_NEAR(r.neck_shape.radius, std::sqrt(1.0 - 0.7 * 0.7), 0.02);
}

// The unit sphere (icosphere level 5, 20,480 faces) with its cap above y = 0.6 cut away: a loop
// of about 120 vertices on the circle of radius 0.8 at y = 0.6. Filled over its own vertices the
// patch is a flat lid at y ~ 0.6; refined and faired (thin plate, held by the rim and the ring
// below it) it is a dome that continues the sphere's slope, so its top rises most of the way to
// the pole (measured: 0.88; a thin plate is not a sphere and comes out flatter: radius 1 - 0.12
// at the top) and its edges are about as long as the sphere's.
TEST(FillHoles, CrownIsRefinedAndFairedIntoADome) {
  TriMesh sphere = test::icosphere(5);
  std::vector<std::size_t> cap;
  for (std::size_t f = 0; f < sphere.faces.size(); ++f) {
    for (const std::uint32_t v : sphere.faces[f]) {
      if (sphere.positions[v].y() > 0.6f) {
        cap.push_back(f);
        break;
      }
    }
  }
  remove_faces(sphere, cap);
  const std::vector<BoundaryLoop> loops = core::boundary_loops(sphere);
  ASSERT_EQ(loops.size(), 1u);
  const std::size_t n = loops[0].vertices.size();
  ASSERT_GT(n, 64u);
  const double mean_edge = core::mean_edge_length(sphere);
  const std::size_t vertices_before = sphere.positions.size();

  TriMesh lid = sphere;
  core::FillParams coarse;
  coarse.dp_vertices = 48;  // two levels: 48 anchors, then the stretches between them
  const core::FillReport rl = core::fill_all_holes(lid, coarse);
  EXPECT_EQ(rl.faces_added, n - 2);
  EXPECT_EQ(rl.vertices_added, 0u);
  EXPECT_TRUE(core::check_topology(lid).clean());

  core::FillParams params = coarse;
  params.refine = true;
  const core::FillReport r = core::fill_all_holes(sphere, params);
  EXPECT_EQ(r.loops_filled, 1u);
  EXPECT_GT(r.vertices_added, n / 2);
  EXPECT_EQ(sphere.positions.size(), vertices_before + r.vertices_added);
  // A closed disc patch of k inner vertices over an n-loop: 2k + n - 2 faces (Euler).
  EXPECT_EQ(r.faces_added, 2 * r.vertices_added + n - 2);
  const core::TopologyReport t = core::check_topology(sphere);
  EXPECT_TRUE(t.clean()) << t.summary();
  EXPECT_EQ(t.boundary_edges, 0u);
  float top = 0.0f;
  double worst_radius = 0.0;
  for (std::size_t v = vertices_before; v < sphere.positions.size(); ++v) {
    top = std::max(top, sphere.positions[v].y());
    worst_radius =
        std::max(worst_radius, std::abs(sphere.positions[v].cast<double>().norm() - 1.0));
  }
  EXPECT_GT(top, 0.85f);          // the lid stays at 0.6
  EXPECT_LT(worst_radius, 0.15);  // a dome near the sphere, nothing flying off
  double longest = 0.0;
  for (std::size_t f = sphere.faces.size() - r.faces_added; f < sphere.faces.size(); ++f) {
    for (std::size_t c = 0; c < 3; ++c) {
      const Vec3d a = sphere.positions[sphere.faces[f][c]].cast<double>();
      const Vec3d b = sphere.positions[sphere.faces[f][(c + 1) % 3]].cast<double>();
      longest = std::max(longest, (a - b).norm());
    }
  }
  EXPECT_LT(longest, 4.0 * mean_edge);  // the lid's chords are ~25 times the mean edge
  RecordProperty("crown_vertices_added", std::to_string(r.vertices_added));
}

// The two-level triangulation of a large convex planar hole: still n - 2 faces covering exactly
// the polygon.
TEST(FillHoles, LargeHoleInTwoLevelsCoversThePolygon) {
  constexpr int n = 300;
  TriMesh m = annulus(n);
  std::vector<BoundaryLoop> loops = core::boundary_loops(m);
  const BoundaryLoop inner = loops[0].vertices.front() == 0 ? loops[0] : loops[1];
  core::FillParams params;
  params.max_loop_vertices = 1000;
  params.dp_vertices = 40;
  const core::FillReport r = core::fill_holes(m, std::vector<BoundaryLoop>{inner}, params);
  EXPECT_EQ(r.faces_added, static_cast<std::size_t>(n - 2));
  EXPECT_NEAR(r.area_added, 0.5 * n * std::sin(2.0 * kPi / n), 1e-4);
  EXPECT_TRUE(core::check_topology(m).clean());
}

TEST(PrepareHead, HoleTooLargeIsAnErrorAndTheHeadIsKept) {
  TriMesh head = test::icosphere(3);
  core::PrepareParams params;
  params.fill.max_loop_vertices = 3;
  remove_faces(head, {0, 3});  // sharing an edge: one 4-loop, far above the neck plane
  const TriMesh holed = head;
  EXPECT_THROW((void)core::prepare_head(head, core::head_neck_plane(head, 0.15), params),
               HoleError);
  EXPECT_EQ(head.faces, holed.faces);
}

}  // namespace
}  // namespace booth
