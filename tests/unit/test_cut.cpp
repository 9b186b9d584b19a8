// SPDX-License-Identifier: Apache-2.0
// Cutting by a plane (core/cut.hpp): exact small cases whose counts follow from how the mesh is
// built, the degenerate case of a plane through vertices and edges, the errors, the narrowest
// section, and the two real meshes (the MakeHuman body at its neck, the Igea head at its neck).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <numbers>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "booth/core/cut.hpp"
#include "booth/core/head.hpp"
#include "booth/core/holes.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/topology.hpp"
#include "test_support.hpp"

namespace booth {
namespace {

using core::CutError;
using core::CutParams;
using core::CutReport;
using core::KeepPart;
using core::Plane;
using core::TriMesh;
using core::Vec3d;
using core::Vec3f;

constexpr double kPi = std::numbers::pi;

// A closed cylinder around +z: `n` vertices per ring, rings at z = heights[j] with radii[j], a
// fan cap at each end; each band quad (i, j), (i+1, j), (i+1, j+1), (i, j+1) split along
// (i, j)-(i+1, j+1). Outward-facing. Faces: 2n per band + 2n for the caps.
TriMesh tube(int n, const std::vector<double>& heights, const std::vector<double>& radii) {
  TriMesh m;
  const int rings = static_cast<int>(heights.size());
  for (int j = 0; j < rings; ++j) {
    for (int i = 0; i < n; ++i) {
      const double t = 2.0 * kPi * i / n;
      m.positions.emplace_back(static_cast<float>(radii[j] * std::cos(t)),
                               static_cast<float>(radii[j] * std::sin(t)),
                               static_cast<float>(heights[j]));
    }
  }
  auto id = [n](int i, int j) { return static_cast<std::uint32_t>(j * n + (i % n)); };
  for (int j = 0; j + 1 < rings; ++j) {
    for (int i = 0; i < n; ++i) {
      m.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  const auto bottom = static_cast<std::uint32_t>(m.positions.size());
  m.positions.emplace_back(0.0f, 0.0f, static_cast<float>(heights.front()));
  const auto top = static_cast<std::uint32_t>(m.positions.size());
  m.positions.emplace_back(0.0f, 0.0f, static_cast<float>(heights.back()));
  for (int i = 0; i < n; ++i) {
    m.faces.push_back({bottom, id(i + 1, 0), id(i, 0)});
    m.faces.push_back({top, id(i, rings - 1), id(i + 1, rings - 1)});
  }
  return m;
}

// The cylinder of radius 1 with rings at z = 0, 1, ..., `bands`.
TriMesh cylinder(int n, int bands) {
  std::vector<double> h;
  std::vector<double> r;
  for (int j = 0; j <= bands; ++j) {
    h.push_back(j);
    r.push_back(1.0);
  }
  return tube(n, h, r);
}

// A torus around +z: major radius R, minor r, n x m quads, each split in two. Outward-facing.
TriMesh torus(int n, int m, double big, double small) {
  TriMesh t;
  for (int j = 0; j < m; ++j) {
    const double v = 2.0 * kPi * j / m;
    for (int i = 0; i < n; ++i) {
      const double u = 2.0 * kPi * i / n;
      const double rr = big + small * std::cos(v);
      t.positions.emplace_back(static_cast<float>(rr * std::cos(u)),
                               static_cast<float>(rr * std::sin(u)),
                               static_cast<float>(small * std::sin(v)));
    }
  }
  auto id = [n, m](int i, int j) { return static_cast<std::uint32_t>((j % m) * n + (i % n)); };
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < n; ++i) {
      t.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      t.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return t;
}

double loop_distance_max(const TriMesh& m, const core::BoundaryLoop& loop, const Plane& p) {
  const Vec3d n = p.normal.normalized();
  double worst = 0.0;
  for (const std::uint32_t v : loop.vertices) {
    worst = std::max(worst, std::abs(n.dot(m.positions[v].cast<double>() - p.point)));
  }
  return worst;
}

// V - E + F over the referenced vertices.
long euler(const TriMesh& m) {
  const core::TopologyReport t = core::check_topology(m);
  return static_cast<long>(t.vertices) - static_cast<long>(t.edges) + static_cast<long>(t.faces);
}

std::string error_of(TriMesh m, const Plane& p, const CutParams& params = {}) {
  try {
    (void)core::cut_by_plane(m, p, params);
  } catch (const CutError& e) {
    return e.what();
  }
  return "(no error)";
}

// ---------------------------------------------------------------------------------------------
// Exact cases.

// Between rings 2 and 3 of a 16-sided cylinder: each of the 16 band quads is crossed on its two
// vertical edges and its diagonal, so the loop has 32 vertices. The quads are planar, so the
// diagonal crossings lie on the chords between the vertical ones: the loop is the regular
// 16-gon, perimeter 2 n sin(pi / n), area (n / 2) sin(2 pi / n). Kept faces: the bottom cap (16),
// two full bands (64), and per crossed quad the kept quad part of one triangle (2) plus the kept
// corner of the other (1): 48.
TEST(Cut, CylinderBetweenRingsGivesTheRegularPolygon) {
  constexpr int n = 16;
  TriMesh m = cylinder(n, 5);
  const Plane p{{0, 0, 2.4}, {0, 0, 1}};
  const CutReport r = core::cut_by_plane(m, p);
  EXPECT_EQ(r.faces_split, 2u * n);
  EXPECT_EQ(r.vertices_added, 2u * n);
  EXPECT_EQ(r.output_faces, 16u + 64u + 48u);
  EXPECT_EQ(m.face_count(), r.output_faces);
  EXPECT_EQ(r.loops_on_plane, 1u);
  EXPECT_EQ(r.other_loops, 0u);
  ASSERT_EQ(r.loop.vertices.size(), 2u * n);
  const core::LoopShape s = core::measure_loop(m, r.loop);
  EXPECT_NEAR(s.perimeter, 2.0 * n * std::sin(kPi / n), 1e-5);
  EXPECT_NEAR(s.area, 0.5 * n * std::sin(2.0 * kPi / n), 1e-5);
  EXPECT_NEAR(s.normal.z(), 1.0, 1e-9);  // the hole faces where the top was: the plane's normal
  EXPECT_NEAR(s.centroid.z(), 2.4, 1e-6);
  EXPECT_LT(loop_distance_max(m, r.loop, p), 1e-6);
  const core::TopologyReport t = core::check_topology(m);
  EXPECT_TRUE(t.clean()) << t.summary();
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(t.boundary_loops, 1u);
  EXPECT_EQ(euler(m), 1);  // a disc
}

// Exactly through ring 2: the ring's vertices are on the plane, its edges become the loop (16
// vertices, nothing added, nothing split), and the faces with two ring vertices and one below are
// kept whole: bottom cap 16 + two bands 64.
TEST(Cut, PlaneThroughARingUsesItsVerticesAndEdges) {
  constexpr int n = 16;
  TriMesh m = cylinder(n, 5);
  const CutReport r = core::cut_by_plane(m, Plane{{0, 0, 2}, {0, 0, 1}});
  EXPECT_EQ(r.vertices_added, 0u);
  EXPECT_EQ(r.faces_split, 0u);
  EXPECT_EQ(r.output_faces, 80u);
  ASSERT_EQ(r.loop.vertices.size(), 16u);
  EXPECT_NEAR(core::measure_loop(m, r.loop).perimeter, 2.0 * n * std::sin(kPi / n), 1e-5);
  EXPECT_TRUE(core::check_topology(m).clean());
  EXPECT_EQ(euler(m), 1);
}

// A vertex within snap * mean edge of the plane is moved onto it rather than making a sliver.
TEST(Cut, VerticesNearThePlaneSnapOntoIt) {
  TriMesh m = cylinder(16, 5);
  const CutReport r = core::cut_by_plane(m, Plane{{0, 0, 2.0 + 1e-6}, {0, 0, 1}});
  EXPECT_EQ(r.vertices_snapped, 16u);
  EXPECT_EQ(r.vertices_added, 0u);
  EXPECT_EQ(r.loop.vertices.size(), 16u);
  for (const std::uint32_t v : r.loop.vertices) EXPECT_NEAR(m.positions[v].z(), 2.0 + 1e-6, 1e-6);
}

// The icosphere (level 3: 1280 faces) cut at a height that meets no vertex: the loop has one
// vertex per edge the plane crosses (counted here independently), lies on the plane, and is close
// to the circle of radius sqrt(1 - h^2) (the inscribed polygon is a little shorter).
TEST(Cut, IcosphereGenericPlaneHasOneVertexPerCrossedEdge) {
  const TriMesh sphere = test::icosphere(3);
  const double h = 0.1234;
  std::set<std::pair<std::uint32_t, std::uint32_t>> crossed;
  for (const core::Face& f : sphere.faces) {
    for (int c = 0; c < 3; ++c) {
      const std::uint32_t a = f[c];
      const std::uint32_t b = f[(c + 1) % 3];
      if ((sphere.positions[a].z() < h) != (sphere.positions[b].z() < h)) {
        crossed.insert(std::minmax(a, b));
      }
    }
  }
  TriMesh m = sphere;
  const Plane p{{0, 0, h}, {0, 0, 1}};
  const CutReport r = core::cut_by_plane(m, p);
  EXPECT_EQ(r.loop.vertices.size(), crossed.size());
  EXPECT_EQ(r.vertices_added, crossed.size());
  EXPECT_LT(loop_distance_max(m, r.loop, p), 1e-6);
  const double circle = 2.0 * kPi * std::sqrt(1.0 - h * h);
  const double perimeter = core::measure_loop(m, r.loop).perimeter;
  EXPECT_LT(perimeter, circle);
  EXPECT_GT(perimeter, 0.99 * circle);
  const core::TopologyReport t = core::check_topology(m);
  EXPECT_TRUE(t.clean()) << t.summary();
  EXPECT_EQ(t.boundary_loops, 1u);
  EXPECT_EQ(euler(m), 1);
}

// Through the equator z = 0, a mirror plane of the icosphere: it holds 4 of the icosahedron's
// vertices and edges between them, and after subdivision more vertices on it and edges crossing it
// at their midpoints. The loop then has one vertex per vertex on the plane plus one per crossed
// edge; the hemisphere kept is a disc facing -z, and its loop faces +z.
TEST(Cut, IcosphereThroughTheEquatorUsesVerticesOnIt) {
  const TriMesh sphere = test::icosphere(2);
  std::size_t on = 0;
  for (const Vec3f& p : sphere.positions) on += p.z() == 0.0f ? 1 : 0;
  std::set<std::pair<std::uint32_t, std::uint32_t>> crossed;
  for (const core::Face& f : sphere.faces) {
    for (int c = 0; c < 3; ++c) {
      const float za = sphere.positions[f[c]].z();
      const float zb = sphere.positions[f[(c + 1) % 3]].z();
      if ((za < 0 && zb > 0) || (za > 0 && zb < 0))
        crossed.insert(std::minmax(f[c], f[(c + 1) % 3]));
    }
  }
  ASSERT_GT(on, 4u);
  TriMesh m = sphere;
  const CutReport r = core::cut_by_plane(m, Plane{{0, 0, 0}, {0, 0, 1}});
  EXPECT_EQ(r.loop.vertices.size(), on + crossed.size());
  EXPECT_EQ(r.vertices_snapped, 0u);
  const core::LoopShape s = core::measure_loop(m, r.loop);
  EXPECT_NEAR(s.normal.z(), 1.0, 1e-9);
  EXPECT_NEAR(s.perimeter, 2.0 * kPi, 0.02 * 2.0 * kPi);
  for (const Vec3f& p : m.positions) EXPECT_LE(p.z(), 1e-6f);
  const core::TopologyReport t = core::check_topology(m);
  EXPECT_TRUE(t.clean()) << t.summary();
  EXPECT_EQ(t.boundary_loops, 1u);
  EXPECT_EQ(euler(m), 1);
}

// The normal says which side goes: flipped, the other half is kept.
TEST(Cut, TheNormalPointsAtThePartDropped) {
  TriMesh m = cylinder(8, 4);
  (void)core::cut_by_plane(m, Plane{{0, 0, 1.5}, {0, 0, -1}});
  for (const Vec3f& p : m.positions) EXPECT_GE(p.z(), 1.5f - 1e-6f);
}

// Two separate bodies crossed by one plane: the largest, the nearest, or both (then two loops).
TEST(Cut, ChoosesTheComponentAskedFor) {
  TriMesh two = cylinder(16, 4);         // 16 * 2 * 4 + 32 = 160 faces, x in [-1, 1]
  const TriMesh small = cylinder(6, 4);  // 6 * 2 * 4 + 12 = 60 faces
  const auto base = static_cast<std::uint32_t>(two.positions.size());
  for (const Vec3f& p : small.positions) two.positions.push_back(p + Vec3f(5, 0, 0));
  for (const core::Face& f : small.faces)
    two.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
  const Plane p{{0, 0, 2.5}, {0, 0, 1}};

  TriMesh largest = two;
  const CutReport r = core::cut_by_plane(largest, p);
  EXPECT_EQ(r.components_found, 2u);
  EXPECT_EQ(r.components_dropped, 1u);
  EXPECT_EQ(r.loop.vertices.size(), 32u);
  EXPECT_LT(core::bounding_box(largest).max.x(), 1.5f);

  TriMesh nearest = two;
  CutParams params;
  params.keep = KeepPart::kNearest;
  params.near = Vec3d(5, 0, 0);
  const CutReport rn = core::cut_by_plane(nearest, p, params);
  EXPECT_EQ(rn.loop.vertices.size(), 12u);
  EXPECT_GT(core::bounding_box(nearest).min.x(), 3.5f);

  params.keep = KeepPart::kAll;
  EXPECT_EQ(error_of(two, p, params),
            "cut: plane through (0, 0, 2.5) with normal (0, 0, 1): the kept part has 2 boundary "
            "loops on the plane, expected 1 (the plane crosses the mesh in 2 places: move or tilt "
            "it)");
  params.require_one_loop = false;
  TriMesh both = two;
  EXPECT_EQ(core::cut_by_plane(both, p, params).loops_on_plane, 2u);
}

// Holes the input had stay and are counted apart from the loop the cut makes.
TEST(Cut, ExistingHolesAreReportedNotCounted) {
  TriMesh m = cylinder(16, 5);
  // The caps come last, bottom and top face in turn: drop the last two top-cap faces, which
  // share an edge, for one hole of 4 vertices far from the plane.
  m.faces.erase(m.faces.end() - 1);
  m.faces.erase(m.faces.end() - 2);
  // The top cap is above the plane, so cut the other way: keep the top, the hole comes along.
  const CutReport r = core::cut_by_plane(m, Plane{{0, 0, 2.5}, {0, 0, -1}});
  EXPECT_EQ(r.loops_on_plane, 1u);
  EXPECT_EQ(r.other_loops, 1u);
  EXPECT_EQ(core::check_topology(m).boundary_loops, 2u);
}

// ---------------------------------------------------------------------------------------------
// Errors: each names the plane and says why; the mesh is left as it was.

TEST(Cut, PlaneThatMissesTheMeshIsAnError) {
  const TriMesh m = cylinder(8, 4);
  EXPECT_EQ(error_of(m, Plane{{0, 0, 7}, {0, 0, 1}}),
            "cut: plane through (0, 0, 7) with normal (0, 0, 1): misses the mesh: no vertex is on "
            "the dropped side (signed distances from -7 to -3), so there is nothing to cut");
  EXPECT_EQ(error_of(m, Plane{{0, 0, -1}, {0, 0, 2}}),
            "cut: plane through (0, 0, -1) with normal (0, 0, 2): misses the mesh: no vertex is "
            "on the kept side (signed distances from 1 to 5), so nothing would be kept; the "
            "normal points away from the part kept");
}

// A torus cut through its axis leaves each half with two loops on the plane.
TEST(Cut, SeveralLoopsOnTheKeptPartAreAnError) {
  TriMesh t = torus(24, 12, 2.0, 0.5);
  const TriMesh before = t;
  EXPECT_EQ(error_of(t, Plane{{0, 0, 0}, {1, 0, 0.1}}),
            "cut: plane through (0, 0, 0) with normal (1, 0, 0.1): the kept part has 2 boundary "
            "loops on the plane, expected 1 (the plane crosses the mesh in 2 places: move or tilt "
            "it)");
  try {
    (void)core::cut_by_plane(t, Plane{{0, 0, 0}, {1, 0, 0.1}});
  } catch (const CutError&) {
  }
  EXPECT_EQ(t.positions, before.positions);  // unchanged on a throw
  EXPECT_EQ(t.faces, before.faces);
}

TEST(Cut, BadPlaneAndNonManifoldInputAreErrors) {
  const TriMesh m = cylinder(8, 4);
  EXPECT_EQ(error_of(m, Plane{{0, 0, 1}, {0, 0, 0}}),
            "cut: plane through (0, 0, 1) with normal (0, 0, 0): the normal must be finite and "
            "not zero, the point finite");
  CutParams params;
  params.snap = 0.5;
  EXPECT_EQ(error_of(m, Plane{{0, 0, 1}, {0, 0, 1}}, params),
            "cut: plane through (0, 0, 1) with normal (0, 0, 1): snap = 0.5: must be in [0, 0.1]");
  TriMesh bad = m;
  bad.faces.push_back(bad.faces.front());  // a duplicate face
  const std::string e = error_of(bad, Plane{{0, 0, 1}, {0, 0, 1}});
  EXPECT_NE(e.find("the input is not a clean manifold ("), std::string::npos) << e;
  EXPECT_NE(e.find("duplicate face"), std::string::npos) << e;
}

// ---------------------------------------------------------------------------------------------
// The narrowest section.

// A vase whose ring radii are 1 + 4 (z - 0.3)^2 at z = 0, 0.1, ..., 1: on the mesh the radius is
// piecewise linear in z, so the section is narrowest exactly at the ring z = 0.3, where it is the
// regular 20-gon of radius 1.
TEST(Section, FindsTheNarrowestRing) {
  std::vector<double> h;
  std::vector<double> r;
  for (int j = 0; j <= 10; ++j) {
    h.push_back(0.1 * j);
    r.push_back(1.0 + 4.0 * (0.1 * j - 0.3) * (0.1 * j - 0.3));
  }
  const TriMesh vase = tube(20, h, r);
  core::SectionSearch s;
  s.up = Vec3d(0, 0, 1);
  s.height = 0.35;
  s.search = 0.25;
  const core::SectionFit fit = core::fit_narrowest_section(vase, s);
  EXPECT_NEAR(fit.height, 0.3, 1e-6);
  EXPECT_NEAR(fit.perimeter, 40.0 * std::sin(kPi / 20), 1e-5);
  EXPECT_EQ(fit.curves, 1u);
  EXPECT_NEAR(fit.plane.point.z(), fit.height, 1e-12);
  EXPECT_NEAR(fit.plane.point.x(), 0.0, 1e-6);
  EXPECT_EQ(fit.plane.normal, Vec3d(0, 0, 1));
  EXPECT_DOUBLE_EQ(fit.window_min, 0.1);
  EXPECT_DOUBLE_EQ(fit.window_max, 0.6);

  // search 0: the section at the height itself.
  s.search = 0.0;
  s.height = 0.5;
  EXPECT_DOUBLE_EQ(core::fit_narrowest_section(vase, s).height, 0.5);
}

// The section between rings 2 and 3 of the 16-sided cylinder is the regular 16-gon (see
// CylinderBetweenRingsGivesTheRegularPolygon): one curve, perimeter 2 n sin(pi / n), area
// (n / 2) sin(2 pi / n), roundness 4 pi area / perimeter^2 = 0.987, centred on the axis. The
// plane's normal may point either way.
TEST(Section, CylinderSectionIsTheRegularPolygon) {
  const TriMesh c = cylinder(16, 4);
  for (const double nz : {1.0, -1.0}) {
    const std::vector<core::SectionCurve> s =
        core::plane_section(c, Plane{Vec3d(0, 0, 2.5), Vec3d(0, 0, nz)});
    ASSERT_EQ(s.size(), 1u);
    const double perimeter = 32.0 * std::sin(kPi / 16);
    const double area = 8.0 * std::sin(2.0 * kPi / 16);
    EXPECT_NEAR(s[0].perimeter, perimeter, 1e-5);
    EXPECT_NEAR(s[0].area, area, 1e-5);
    EXPECT_NEAR(s[0].roundness(), 4.0 * kPi * area / (perimeter * perimeter), 1e-5);
    EXPECT_NEAR(s[0].roundness(), 0.987, 1e-3);
    EXPECT_NEAR((s[0].centroid - Vec3d(0, 0, 2.5)).norm(), 0.0, 1e-6);
    EXPECT_EQ(s[0].segments, 32u);  // each quad crossed on both triangles (see the cut test)
  }
  // A plane beside the mesh crosses nothing.
  EXPECT_TRUE(core::plane_section(c, Plane{Vec3d(0, 0, 9), Vec3d(0, 0, 1)}).empty());
  EXPECT_THROW((void)core::plane_section(c, Plane{Vec3d(0, 0, 1), Vec3d::Zero()}), CutError);
}

// A torus around +z (major radius 3, minor 1) crossed just above its equator: two curves, the
// outer one (radius about 4) first, then the inner one (about 2), both round and centred.
TEST(Section, CurvesComeLargestFirst) {
  const TriMesh t = torus(48, 24, 3.0, 1.0);
  const std::vector<core::SectionCurve> s =
      core::plane_section(t, Plane{Vec3d(0, 0, 0.01), Vec3d(0, 0, 1)});
  ASSERT_EQ(s.size(), 2u);
  EXPECT_NEAR(std::sqrt(s[0].area / kPi), 4.0, 0.02);
  EXPECT_NEAR(std::sqrt(s[1].area / kPi), 2.0, 0.02);
  EXPECT_GT(s[0].roundness(), 0.99);
  EXPECT_GT(s[1].roundness(), 0.99);
  EXPECT_NEAR(s[0].centroid.head<2>().norm(), 0.0, 1e-6);
}

// ---------------------------------------------------------------------------------------------
// prepare_head on a neck (the cylinder's axis is +z here, so "up" is +z and the neck plane's
// normal -z).

// A hole the neck plane crosses (one quad of the band from z = 1 to 2 taken away) is filled
// before the cut: the neck loop is the section of the closed surface, every vertex on the plane
// and its perimeter the 16-gon's (the quad is planar, so the patch's diagonal crosses on the
// chord). Cut first, the plane would have met the hole and the loop run round its rim.
TEST(PrepareHead, AHoleTheNeckPlaneCrossesIsFilledFirst) {
  TriMesh neck = cylinder(16, 4);
  // Band j = 1 (z from 1 to 2) holds faces 32..63: quad i = 0 is faces 32 and 33.
  neck.faces.erase(neck.faces.begin() + 32, neck.faces.begin() + 34);
  ASSERT_EQ(core::check_topology(neck).boundary_loops, 1u);
  const Plane plane{Vec3d(0, 0, 1.5), Vec3d(0, 0, -1)};
  const core::PrepareReport r = core::prepare_head(neck, plane);
  EXPECT_EQ(r.fill.loops_filled, 1u);
  EXPECT_EQ(r.cut.other_loops, 0u);
  EXPECT_EQ(core::check_topology(neck).boundary_loops, 1u);
  EXPECT_LE(loop_distance_max(neck, r.neck, plane), 1e-6);
  EXPECT_NEAR(r.neck_shape.perimeter, 32.0 * std::sin(kPi / 16), 1e-5);
  EXPECT_NEAR(r.neck_roundness, 0.987, 1e-3);
}

// A neck that ends in a ragged rim: its lowest ring (z = 0.5) is a star (radii 1 and 0.3 in
// turn), the rings above it round, closed by the caps. At the plane given (z = 0.55) the section
// is nearly the star; the search (up to 1.5 into the head, 31 heights) moves the cut up to where
// the section is round: within 10% of the best roundness (the 16-gon's, 0.987 from z = 1 up),
// and the lowest such height, so below z = 1 + the step.
TEST(PrepareHead, TheSearchMovesTheCutAboveARaggedEnd) {
  std::vector<double> h{0.0, 0.5, 1.0, 2.0, 3.0};
  TriMesh neck = tube(16, h, {1.0, 1.0, 1.0, 1.0, 1.0});
  for (int i = 0; i < 16; i += 2) {
    core::Vec3f& p = neck.positions[static_cast<std::size_t>(16 + i)];  // ring 1
    p.x() *= 0.3f;
    p.y() *= 0.3f;
  }
  const Plane plane{Vec3d(0, 0, 0.55), Vec3d(0, 0, -1)};
  TriMesh as_given = neck;
  const core::PrepareReport given = core::prepare_head(as_given, plane);
  EXPECT_LT(given.neck_roundness, 0.8);
  EXPECT_EQ(given.sections_tried, 1u);

  core::PrepareParams params;
  params.neck_search = 1.5;
  params.neck_samples = 31;  // every 0.05
  const core::PrepareReport r = core::prepare_head(neck, plane, params);
  EXPECT_EQ(r.sections_tried, 31u);
  EXPECT_GE(r.neck_roundness, 0.9 * 0.987);
  EXPECT_GT(r.neck_shift, 0.0);
  EXPECT_LE(r.neck_shift, 1.0 - 0.55 + 0.05 + 1e-9);
  EXPECT_EQ(core::check_topology(neck).boundary_loops, 1u);
  const Plane cut{plane.point + Vec3d(0, 0, r.neck_shift), plane.normal};
  EXPECT_LE(loop_distance_max(neck, r.neck, cut), 1e-5);

  EXPECT_THROW((void)core::prepare_head(neck, plane,
                                        [] {
                                          core::PrepareParams p;
                                          p.neck_search = 1.0;
                                          p.neck_samples = 1;
                                          return p;
                                        }()),
               CutError);
}

TEST(Section, WindowThatMissesTheMeshIsAnError) {
  core::SectionSearch s;
  s.up = Vec3d(0, 0, 1);
  s.height = 9;
  s.search = 1;
  try {
    (void)core::fit_narrowest_section(cylinder(8, 4), s);
    FAIL() << "no error";
  } catch (const CutError& e) {
    EXPECT_STREQ(e.what(),
                 "fit_narrowest_section: the heights 8 to 10 along up miss the mesh, whose heights "
                 "span 0 to 4");
  }
}

// ---------------------------------------------------------------------------------------------
// The real meshes.

// The MakeHuman body (decimetres, +Y up, 16.66 tall with its feet at -8.17): its neck runs from
// the top of the shoulders (about y = 5.75) to under the jaw (about y = 6.15), and the section
// there is one curve of about 3.2 to 3.6 dm. Cut at the narrowest section between 5.9 and 6.1, it
// leaves one loop and a clean, single-component body.
TEST(RealMeshes, MakeHumanCutAtTheNeckLeavesOneLoop) {
  TriMesh body = core::read_mesh(test::data_path("makehuman-body.obj"));
  ASSERT_EQ(body.face_count(), 26756u);
  core::SectionSearch s;
  s.height = 6.0;
  s.search = 0.1;
  const core::SectionFit fit = core::fit_narrowest_section(body, s);
  EXPECT_GE(fit.height, 5.9);
  EXPECT_LE(fit.height, 6.1);
  EXPECT_EQ(fit.curves, 1u);
  EXPECT_GT(fit.perimeter, 3.0);
  EXPECT_LT(fit.perimeter, 3.7);
  const CutReport r = core::cut_by_plane(body, fit.plane);
  EXPECT_EQ(r.loops_on_plane, 1u);
  EXPECT_EQ(r.other_loops, 0u);
  const core::TopologyReport t = core::check_topology(body);
  EXPECT_TRUE(t.clean()) << t.summary();
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(t.boundary_loops, 1u);
  EXPECT_LT(core::bounding_box(body).max.y(), fit.height + 1e-4);
  const core::LoopShape neck = core::measure_loop(body, r.loop);
  EXPECT_NEAR(neck.perimeter, fit.perimeter, 1e-3);
  EXPECT_GT(neck.normal.y(), 0.999);
}

// The Igea head (its own units, +y up, 0.0993 tall) at 0.2 of its height from the bottom, the
// middle of its neck (core/head.hpp says how that fraction was chosen): one loop, the head kept
// above it.
TEST(RealMeshes, IgeaCutAtTheNeckLeavesOneLoop) {
  TriMesh head = core::read_mesh(test::data_path("igea-head.ply"));
  const Plane p = core::head_neck_plane(head);
  EXPECT_NEAR(p.point.y(), -0.049669 + 0.2 * 0.099338, 1e-5);
  EXPECT_EQ(p.normal, Vec3d(0, -1, 0));
  const CutReport r = core::cut_by_plane(head, p);
  EXPECT_EQ(r.loops_on_plane, 1u);
  EXPECT_EQ(r.other_loops, 0u);
  const core::TopologyReport t = core::check_topology(head);
  EXPECT_TRUE(t.clean()) << t.summary();
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(t.boundary_loops, 1u);
  const core::LoopShape neck = core::measure_loop(head, r.loop);
  EXPECT_LT(neck.normal.y(), -0.999);  // out of the head, down
  EXPECT_NEAR(neck.perimeter, 0.160, 0.01);
}

}  // namespace
}  // namespace booth
