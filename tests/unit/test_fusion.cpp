// SPDX-License-Identifier: Apache-2.0
// The fusion of a head with a body template (core/fusion.hpp). The small cases are two "cups"
// (open cylinders of radius 1 closed at the far end by a fan), whose counts follow from how they
// are built; the large one is the Igea head on the shipped MakeHuman template.

#if BOOTH_TEST_HAVE_CGAL
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#endif
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <iterator>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "booth/config/body_template.hpp"
#include "booth/core/avatar.hpp"
#include "booth/core/fusion.hpp"
#include "booth/core/head.hpp"
#include "booth/core/head_frame.hpp"
#include "booth/core/holes.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/simplify.hpp"
#include "booth/core/topology.hpp"
#include "test_support.hpp"

namespace booth {
namespace {

using core::FusionError;
using core::TriMesh;

constexpr double kPi = std::numbers::pi;

double signed_volume(const TriMesh& m) {
  double v = 0.0;
  for (const core::Face& f : m.faces) {
    v += m.positions[f[0]].cast<double>().dot(
             m.positions[f[1]].cast<double>().cross(m.positions[f[2]].cast<double>())) /
         6.0;
  }
  return v;
}

// A cylinder of radius 1 with n segments and `rings` rows of quads from y_open (the open end) to
// y_closed, closed there by a fan to a centre vertex: n (rings + 1) + 1 vertices,
// n (2 rings + 1) faces, one boundary loop of n vertices, oriented outward.
TriMesh cup(std::uint32_t n, std::uint32_t rings, float y_open, float y_closed,
            double phase = 0.0) {
  TriMesh m;
  for (std::uint32_t k = 0; k <= rings; ++k) {
    const float y =
        y_open + (y_closed - y_open) * static_cast<float>(k) / static_cast<float>(rings);
    for (std::uint32_t i = 0; i < n; ++i) {
      const double a = 2.0 * kPi * i / n + phase;
      m.positions.emplace_back(static_cast<float>(std::cos(a)), y, static_cast<float>(std::sin(a)));
    }
  }
  const std::uint32_t apex = static_cast<std::uint32_t>(m.positions.size());
  m.positions.emplace_back(0.0f, y_closed, 0.0f);
  for (std::uint32_t k = 0; k < rings; ++k) {
    for (std::uint32_t i = 0; i < n; ++i) {
      const std::uint32_t a = k * n + i, b = k * n + (i + 1) % n;
      m.faces.push_back({a, b, b + n});
      m.faces.push_back({a, b + n, a + n});
    }
  }
  for (std::uint32_t i = 0; i < n; ++i) {
    m.faces.push_back({rings * n + i, rings * n + (i + 1) % n, apex});
  }
  // The closed end's side decides which way is out: check it with the volume of the closed-up
  // shape (the open rim's missing disc only changes it by a little).
  TriMesh closed = m;
  (void)core::fill_all_holes(closed);
  if (signed_volume(closed) < 0.0) {
    for (core::Face& f : m.faces) std::swap(f[1], f[2]);
  }
  return m;
}

core::BoundaryLoop only_loop(const TriMesh& m) {
  const std::vector<core::BoundaryLoop> loops = core::boundary_loops(m);
  EXPECT_EQ(loops.size(), 1u);
  return loops.at(0);
}

// The B-spline of eq. 6 is the cubic 3 s^2 - 2 s^3 (fusion.hpp: its control values are that
// cubic's Bezier form with the knot 1/2 inserted): the reference, with its flat ends.
TEST(Fusion, BlendIsTheCubicBSplineWithFlatEnds) {
  for (int i = 0; i <= 64; ++i) {
    const double s = i / 64.0;
    EXPECT_NEAR(core::fusion_blend(s), s * s * (3.0 - 2.0 * s), 1e-15) << s;
    EXPECT_NEAR(core::fusion_blend(1.0 - s), 1.0 - core::fusion_blend(s), 1e-15) << s;
  }
  EXPECT_EQ(core::fusion_blend(0.0), 0.0);
  EXPECT_EQ(core::fusion_blend(1.0), 1.0);
  EXPECT_NEAR((core::fusion_blend(1e-4) - core::fusion_blend(0.0)) / 1e-4, 0.0, 1e-3);
  EXPECT_NEAR((core::fusion_blend(1.0) - core::fusion_blend(1.0 - 1e-4)) / 1e-4, 0.0, 1e-3);
  EXPECT_EQ(core::fusion_blend(-1.0), 0.0);
  EXPECT_EQ(core::fusion_blend(2.0), 1.0);
}

TEST(Fusion, VariantNames) {
  EXPECT_EQ(core::parse_fusion_variant("original"), core::FusionVariant::kOriginal);
  EXPECT_EQ(core::parse_fusion_variant("improved"), core::FusionVariant::kImproved);
  EXPECT_STREQ(core::to_string(core::FusionVariant::kOriginal), "original");
  try {
    (void)core::parse_fusion_variant("zipper");
    ADD_FAILURE() << "no error";
  } catch (const FusionError& e) {
    EXPECT_STREQ(e.what(), "fuse: fusion variant \"zipper\": must be original or improved");
  }
}

#if BOOTH_TEST_HAVE_CGAL
// CGAL's intersecting face pairs of `m`, by CGAL's face index (m.faces' order, less the faces its
// mesh refused); `whole` says whether it took every face.
std::vector<std::pair<std::size_t, std::size_t>> cgal_intersecting_pairs(const TriMesh& m,
                                                                         bool& whole) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;
  Mesh sm;
  std::vector<Mesh::Vertex_index> vs;
  for (const core::Vec3f& p : m.positions) vs.push_back(sm.add_vertex({p.x(), p.y(), p.z()}));
  whole = true;
  for (const core::Face& f : m.faces) {
    if (sm.add_face(vs[f[0]], vs[f[1]], vs[f[2]]) == Mesh::null_face()) whole = false;
  }
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> pairs;
  CGAL::Polygon_mesh_processing::self_intersections(sm, std::back_inserter(pairs));
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (const auto& pr : pairs) out.emplace_back(pr.first.idx(), pr.second.idx());
  return out;
}
#endif

// Pairs of faces that intersect other than along their shared vertices or edge, by CGAL's
// Polygon Mesh Processing on the float positions as they are; std::nullopt in a build without
// CGAL (a cross build), which says so once.
std::optional<std::size_t> self_intersections(const TriMesh& m) {
#if !BOOTH_TEST_HAVE_CGAL
  static const bool said = [] {
    std::cerr << "test_fusion: self-intersections not checked: no CGAL in this build (the native "
                 "build checks them)\n";
    return true;
  }();
  (void)said;
  (void)m;
  return std::nullopt;
#else
  bool whole = true;
  const auto pairs = cgal_intersecting_pairs(m, whole);
  return whole ? pairs.size() : m.face_count();
#endif
}

// CGAL's count of intersecting face pairs with a face from `first` on in one of them (the seam:
// Fc's faces are the output's last), to compare with FusionReport::seam_intersections;
// std::nullopt without CGAL.
std::optional<std::size_t> cgal_pairs_from(const TriMesh& m, std::size_t first) {
#if !BOOTH_TEST_HAVE_CGAL
  (void)m;
  (void)first;
  return std::nullopt;
#else
  bool whole = true;  // faces CGAL's mesh refuses are left out of the count
  const auto pairs = cgal_intersecting_pairs(m, whole);
  std::size_t n = 0;
  for (const auto& [a, b] : pairs) n += a >= first || b >= first ? 1 : 0;
  return n;
#endif
}

// Largest angle between the normals of the two faces across an edge whose ends both satisfy
// `on`, degrees: how sharply the surface bends across a line of the mesh.
template <class Pred>
double max_angle_across(const TriMesh& m, Pred on) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::size_t>> faces;
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    for (std::size_t i = 0; i < 3; ++i) {
      const std::uint32_t a = m.faces[f][i], b = m.faces[f][(i + 1) % 3];
      if (on(m.positions[a]) && on(m.positions[b]))
        faces[{std::min(a, b), std::max(a, b)}].push_back(f);
    }
  }
  double worst = 0.0;
  for (const auto& [e, fs] : faces) {
    if (fs.size() != 2) continue;
    const core::Vec3d a = core::face_cross(m, fs[0]).normalized();
    const core::Vec3d b = core::face_cross(m, fs[1]).normalized();
    worst = std::max(worst, std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / kPi);
  }
  return worst;
}

void expect_closed_manifold(const core::FusionResult& r) {
  const core::TopologyReport topo = core::check_topology(r.mesh);
  EXPECT_TRUE(topo.clean()) << topo.summary();
  EXPECT_EQ(topo.boundary_edges, 0u);
  EXPECT_EQ(topo.components, 1u);
  EXPECT_EQ(r.mesh.face_count(), 2 * r.mesh.vertex_count() - 4);  // Euler: a closed sphere
  EXPECT_GT(signed_volume(r.mesh), 0.0);                          // outward
  if (const auto n = self_intersections(r.mesh)) {
    EXPECT_EQ(*n, 0u);
  }
  EXPECT_EQ(r.report.seam_intersections, 0u);  // the product's own check agrees
  ASSERT_EQ(r.flags.size(), r.mesh.vertex_count());
}

// Head: 16 segments from y = 0 (open) up to 1; body: 24 segments from y = -0.3 (open) down to
// -1.3 turned by 0.1 rad (so that no vertex of one band maps exactly onto an edge of the other:
// special position the overlay does not resolve), both 4 rows of quads 0.25 high. Two rings each:
// F1 is the head's first two rows (3 x 16 vertices, 64 faces), its rim A the circle y = 0.5; F2 the
// body's (3 x 24, 96 faces), B at y = -0.8. Both bands lie on the same cylinder, so the fused
// surface must stay on it (within the 16-gon's chord sag) and meet A and B without a crease.
TEST(Fusion, TwoCupsMakeOneClosedCylinderInBothVariants) {
  const TriMesh head = cup(16, 4, 0.0f, 1.0f);
  const TriMesh body = cup(24, 4, -0.3f, -1.3f, 0.1);
  ASSERT_EQ(head.vertex_count(), 16u * 5 + 1);
  ASSERT_EQ(head.face_count(), 16u * 9);
  std::vector<std::uint8_t> flags(head.vertex_count(), 0);
  for (std::size_t v = 0; v < head.vertex_count(); ++v) flags[v] = head.positions[v].y() > 0.6f;
  const auto flagged = static_cast<std::size_t>(std::count(flags.begin(), flags.end(), 1));

  std::size_t fc[2] = {0, 0};
  for (const core::FusionVariant variant :
       {core::FusionVariant::kOriginal, core::FusionVariant::kImproved}) {
    SCOPED_TRACE(core::to_string(variant));
    core::FusionParams params;
    params.variant = variant;
    params.band_width = 0.0;
    params.band_rings = 2;
    const core::FusionResult r =
        core::fuse(head, only_loop(head), body, only_loop(body), params, flags);
    expect_closed_manifold(r);
    EXPECT_EQ(r.report.f1_vertices, 48u);
    EXPECT_EQ(r.report.f1_faces, 64u);
    EXPECT_EQ(r.report.f2_vertices, 72u);
    EXPECT_EQ(r.report.f2_faces, 96u);
    EXPECT_EQ(r.report.head_rings, 2u);
    EXPECT_EQ(r.report.body_rings, 2u);
    EXPECT_EQ(r.report.fc_vertices,
              r.report.inherited_f1 + r.report.inherited_f2 + r.report.vertices_added);
    EXPECT_EQ(static_cast<std::size_t>(std::count(r.flags.begin(), r.flags.end(), 1)), flagged);
    fc[variant == core::FusionVariant::kImproved ? 1 : 0] = r.report.fc_vertices;

    const double sag = std::cos(kPi / 16.0);
    for (const core::Vec3f& p : r.mesh.positions) {
      if (p.y() > 0.51f || p.y() < -0.81f) continue;  // the transition (the apexes are elsewhere)
      const double radius = std::hypot(p.x(), p.z());
      EXPECT_GE(radius, sag - 1e-3) << p.transpose();
      EXPECT_LE(radius, 1.0 + 1e-4) << p.transpose();
    }
    // Across A and B: the input's faces there are coplanar (one cylinder column); the fused
    // surface bends across them no more than a 16-gon's column turns (22.5 degrees) would.
    auto at = [](float y0) {
      return [y0](const core::Vec3f& p) { return std::abs(p.y() - y0) < 1e-4f; };
    };
    EXPECT_LT(max_angle_across(r.mesh, at(0.5f)), 5.0);
    EXPECT_LT(max_angle_across(r.mesh, at(-0.8f)), 5.0);
    EXPECT_LT(r.report.rim_angle_deg, 5.0);
  }
  EXPECT_LT(fc[1], fc[0]);  // the improved transition has fewer vertices
}

// Rings: one ring of faces per side when asked; a band given in mesh units is the faces with a
// vertex nearer than that along the edges (0.3: the first row of the head, 0.25 high, and the
// loop's next ring, whose vertices are 0.25 away; the 24-gon's rim edges are shorter).
TEST(Fusion, BandWidthInRingsOrUnits) {
  const TriMesh head = cup(16, 4, 0.0f, 1.0f);
  const TriMesh body = cup(24, 4, -0.3f, -1.3f);
  core::FusionParams p;
  p.band_width = 0.0;
  p.band_rings = 1;
  core::FusionResult r = core::fuse(head, only_loop(head), body, only_loop(body), p);
  expect_closed_manifold(r);
  EXPECT_EQ(r.report.f1_faces, 32u);
  EXPECT_EQ(r.report.f2_faces, 48u);
  p.band_width = 0.3;
  r = core::fuse(head, only_loop(head), body, only_loop(body), p);
  expect_closed_manifold(r);
  EXPECT_EQ(r.report.head_rings, 2u);
  EXPECT_EQ(r.report.body_rings, 2u);
}

// The first boundary loop, or none when there is none or boundary_loops refuses the mesh (as
// for a non-manifold one: fuse must then say so itself).
core::BoundaryLoop first_loop(const TriMesh& m) {
  try {
    const std::vector<core::BoundaryLoop> loops = core::boundary_loops(m);
    if (!loops.empty()) return loops[0];
  } catch (const std::invalid_argument&) {
  }
  return {};
}

std::string fuse_error(const TriMesh& head, const TriMesh& body) {
  try {
    (void)core::fuse(head, first_loop(head), body, first_loop(body));
  } catch (const FusionError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Fusion, BadInputsAreRefused) {
  const TriMesh body = cup(24, 4, -0.3f, -1.3f);
  TriMesh two_loops = cup(16, 4, 0.0f, 1.0f);
  two_loops.faces.erase(two_loops.faces.begin() + 40);  // a hole in the side
  EXPECT_EQ(fuse_error(two_loops, body).rfind("fuse: the head has 2 boundary loops, expected", 0),
            0u)
      << fuse_error(two_loops, body);

  const TriMesh closed = test::icosphere(1);
  EXPECT_EQ(fuse_error(cup(16, 4, 0.0f, 1.0f), closed)
                .rfind("fuse: the body has 0 boundary loops, expected exactly 1 (its neck)", 0),
            0u)
      << fuse_error(cup(16, 4, 0.0f, 1.0f), closed);

  TriMesh fin = cup(16, 4, 0.0f, 1.0f);  // a third face on an edge: non-manifold
  fin.positions.emplace_back(5.0f, 0.5f, 0.0f);
  const core::Face e = fin.faces[60];  // between rings 1 and 2: away from the rim
  fin.faces.push_back({e[1], e[0], static_cast<std::uint32_t>(fin.positions.size() - 1)});
  EXPECT_EQ(fuse_error(fin, body).rfind("fuse: the head is not a clean 2-manifold", 0), 0u)
      << fuse_error(fin, body);

  // The head upside down (open upwards, like the body): the loops do not face each other.
  const TriMesh wrong = cup(16, 4, 0.0f, -1.0f);
  EXPECT_NE(fuse_error(wrong, body).find("do not face each other"), std::string::npos)
      << fuse_error(wrong, body);

  const TriMesh head = cup(16, 4, 0.0f, 1.0f);
  core::FusionParams p;
  p.band_width = 0.0;
  p.band_rings = 0;
  EXPECT_THROW((void)core::fuse(head, only_loop(head), body, only_loop(body), p), FusionError);
  p.band_rings = 2;
  p.band_width = -1.0;
  EXPECT_THROW((void)core::fuse(head, only_loop(head), body, only_loop(body), p), FusionError);
  const std::vector<std::uint8_t> short_flags(3, 0);
  EXPECT_THROW((void)core::fuse(head, only_loop(head), body, only_loop(body), {}, short_flags),
               FusionError);
}

// The Igea head, decimated to 20k faces, cut at its neck, aligned onto the shipped MakeHuman
// template and fused in both variants: closed, clean, free of self-intersections; the improved
// transition smaller than the original and adding at most 5% of the head's vertices (the
// issue's target); the improved surface no more creased across A and B than the inputs are there
// plus 10 degrees; every new vertex near the inputs.
TEST(Fusion, IgeaOnTheShippedTemplateInBothVariants) {
  const core::LoadedTemplate tpl = core::load_template(
      config::load_body_template(test::data_path("../../config/bodies/makehuman/makehuman.toml")));
  TriMesh head = core::read_mesh(test::data_path("igea-head.ply"));
  core::SimplifyParams sp;
  sp.target_faces = 20000;
  (void)core::simplify(head, sp);
  const core::PrepareReport prep = core::prepare_head(head, core::head_neck_plane(head));
  (void)core::align_head_to_template(head, prep.neck, tpl.neck);

  std::size_t fc[2] = {0, 0};
  for (const core::FusionVariant variant :
       {core::FusionVariant::kOriginal, core::FusionVariant::kImproved}) {
    SCOPED_TRACE(core::to_string(variant));
    core::FusionParams params;
    params.variant = variant;
    const core::FusionResult r = core::fuse(head, prep.neck, tpl.mesh, tpl.neck_loop, params);
    expect_closed_manifold(r);
    EXPECT_GT(r.report.f1_faces, 0u);
    EXPECT_GT(r.report.f2_faces, 0u);
    // The overlay's cells along A and B include slivers (crossings just beside a rim vertex),
    // whose normals are noise: the crease bound holds for the improved variant only (the
    // original's is in the benchmark's table).
    if (variant == core::FusionVariant::kImproved) {
      EXPECT_LE(r.report.rim_angle_deg, r.report.input_rim_angle_deg + 10.0);
    }
    fc[variant == core::FusionVariant::kImproved ? 1 : 0] = r.report.fc_vertices;
    if (variant == core::FusionVariant::kImproved) {
      EXPECT_LE(r.report.vertices_added, head.vertex_count() / 20);
    }
    // Fc's own vertices come last (after the kept head's and body's): within 3 cm of an input
    // vertex (two rings of the template's neck are about 3 cm).
    const std::size_t tail = std::min(r.report.fc_vertices, r.mesh.vertex_count());
    for (std::size_t v = r.mesh.vertex_count() - tail; v < r.mesh.vertex_count(); ++v) {
      const core::Vec3f p = r.mesh.positions[v];
      float nearest = std::numeric_limits<float>::infinity();
      for (const core::Vec3f& q : head.positions) nearest = std::min(nearest, (q - p).norm());
      for (const core::Vec3f& q : tpl.mesh.positions) nearest = std::min(nearest, (q - p).norm());
      EXPECT_LE(nearest, 0.03f) << v;
    }
  }
  EXPECT_LT(fc[1], fc[0]);
}

// A real reconstruction (tests/data/igea-recon-30k.ply: booth synth, reconstruct, clean,
// simplify to 30k faces; tests/data/README.md) through the appliance's own steps (pipeline.cpp's
// fuse step, with its parameters): head frame, into the booth's frame, neck cut with the search
// and the crown filled, aligned onto the shipped template, fused. Its neck ends 2 cm below the
// chin in a noisy cap with holes; cut there before the holes were filled, the neck loop ran
// round them (378 vertices, 0.70 m round a disc of radius 3.5 cm) and no band beside it mapped:
// the fusion fell back to the zipper. Now it must be the FCF fusion in both variants, closed,
// manifold, outward, the improved one adding at most 5% of the head's vertices. Self-
// intersections: the hole filler's patches under the chin crossed the head (201 pairs by CGAL in
// the prepared head, all in faired patches) until each patch was checked and made again where it
// crossed, and the surface folding over a hole taken away (core/head.hpp); one patch still
// crossed, 2 pairs, until the prepared head was checked whole and repaired locally (untangle.hpp:
// the faces around each pair taken away and refilled). Now the head has none, by the product's
// check and by CGAL's, and neither fusion adds any.
TEST(Fusion, AReconstructedHeadGetsTheFcfFusionNotTheFallback) {
  const core::LoadedTemplate tpl = core::load_template(
      config::load_body_template(test::data_path("../../config/bodies/makehuman/makehuman.toml")));
  // boothd's own chain (core/avatar.hpp) with its parameters for a scan.
  core::AvatarParams scan;
  scan.neck = core::NeckCut::kHeadFrame;
  scan.orient_by_head_frame = true;
  const core::PreparedHead prepared =
      core::prepare_avatar_head(core::read_mesh(test::data_path("igea-recon-30k.ply")), scan);
  ASSERT_TRUE(prepared.report.head_frame->neck_clamped);  // the case: the mesh ends above the
                                                          // wanted neck plane
  const core::PrepareReport& prep = *prepared.report.prepare;
  EXPECT_GT(prep.neck_roundness, 0.6);
  const core::LoopShape& neck = prep.neck_shape;
  EXPECT_LT(neck.perimeter, 1.5 * 2.0 * kPi * neck.radius) << neck.vertices << " vertices";
  EXPECT_GT(prep.untangle.pairs_before, 0u);  // the case: something crossed before the repair
  EXPECT_EQ(prep.untangle.pairs_after, 0u);
  TriMesh head = prepared.mesh;
  (void)core::align_head_to_template(head, prepared.neck, tpl.neck);
  const std::optional<std::size_t> head_pairs = self_intersections(head);
  if (head_pairs) {
    EXPECT_EQ(*head_pairs, 0u);  // CGAL agrees
  }

  for (const core::FusionVariant variant :
       {core::FusionVariant::kImproved, core::FusionVariant::kOriginal}) {
    SCOPED_TRACE(core::to_string(variant));
    scan.fusion.variant = variant;
    const core::Avatar a = core::fuse_avatar_head(prepared, tpl, scan);
    const struct {
      const TriMesh& mesh;
      const std::vector<std::uint8_t>& flags;
      const core::FusionReport& report;
    } r{a.mesh, a.flags, a.report.fusion};
    ASSERT_TRUE(a.frame.has_value());
    EXPECT_EQ(r.report.fallback, "");
    EXPECT_GT(r.report.f1_faces, 0u);
    EXPECT_GT(r.report.head_rings, 1u);
    const core::TopologyReport topo = core::check_topology(r.mesh);
    EXPECT_TRUE(topo.clean()) << topo.summary();
    EXPECT_EQ(topo.boundary_edges, 0u);
    EXPECT_EQ(topo.components, 1u);
    EXPECT_EQ(r.mesh.face_count(), 2 * r.mesh.vertex_count() - 4);  // Euler: a closed sphere
    EXPECT_GT(signed_volume(r.mesh), 0.0);
    ASSERT_EQ(r.flags.size(), r.mesh.vertex_count());
    if (const auto n = self_intersections(r.mesh)) {
      EXPECT_EQ(*n, 0u);
    }
    EXPECT_EQ(r.report.seam_intersections, 0u);
    // The product's seam check (core/intersect.hpp) agrees with CGAL there.
    if (const auto n = cgal_pairs_from(r.mesh, r.mesh.face_count() - r.report.fc_faces)) {
      EXPECT_EQ(r.report.seam_intersections, *n);
    }
    if (variant == core::FusionVariant::kImproved) {
      EXPECT_LE(r.report.vertices_added, head.vertex_count() / 20);
      EXPECT_LE(r.report.rim_angle_deg, r.report.input_rim_angle_deg + 10.0);
    }
  }
}

}  // namespace
}  // namespace booth
