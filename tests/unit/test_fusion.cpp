// The fusion of a head with a body template (core/fusion.hpp). The small cases are two "cups"
// (open cylinders of radius 1 closed at the far end by a fan), whose counts follow from how they
// are built; the large one is the Igea head on the shipped MakeHuman template.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "booth/config/body_template.hpp"
#include "booth/core/fusion.hpp"
#include "booth/core/head.hpp"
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
TriMesh cup(std::uint32_t n, std::uint32_t rings, float y_open, float y_closed) {
  TriMesh m;
  for (std::uint32_t k = 0; k <= rings; ++k) {
    const float y =
        y_open + (y_closed - y_open) * static_cast<float>(k) / static_cast<float>(rings);
    for (std::uint32_t i = 0; i < n; ++i) {
      const double a = 2.0 * kPi * i / n;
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

TEST(Fusion, BlendIsACubicWithFlatEnds) {
  EXPECT_EQ(core::fusion_blend(0.0), 0.0);
  EXPECT_EQ(core::fusion_blend(1.0), 1.0);
  EXPECT_EQ(core::fusion_blend(0.5), 0.5);
  EXPECT_NEAR((core::fusion_blend(1e-4) - core::fusion_blend(0.0)) / 1e-4, 0.0, 1e-3);
  EXPECT_NEAR((core::fusion_blend(1.0) - core::fusion_blend(1.0 - 1e-4)) / 1e-4, 0.0, 1e-3);
  EXPECT_EQ(core::fusion_blend(-1.0), 0.0);
  EXPECT_EQ(core::fusion_blend(2.0), 1.0);
}

// Head: 16 segments from y = 0 (open) up to 1; body: 24 segments from y = -0.3 (open) down to
// -1.3, both 4 rows. Bands as rings of faces (band_width 0, band_rings 1): one ring removed each
// side takes each rim 0.25 away from its loop: a gap of 0.8 over a mean rim edge of about 2 pi / 20
// = 0.31 gives round(2.55) = 3 rows, so 2 rows of min(16, 24) = 16 vertices (the coarser rim) are
// added. The two surfaces are the same cylinder, and both continue straight along it, so every new
// vertex lies on it (within the 16-gon's chord sag).
TEST(Fusion, TwoCupsMakeOneClosedCylinder) {
  const TriMesh head = cup(16, 4, 0.0f, 1.0f);
  const TriMesh body = cup(24, 4, -0.3f, -1.3f);
  ASSERT_EQ(head.vertex_count(), 16u * 5 + 1);
  ASSERT_EQ(head.face_count(), 16u * 9);
  std::vector<std::uint8_t> flags(head.vertex_count(), 0);
  for (std::size_t v = 0; v < head.vertex_count(); ++v) flags[v] = head.positions[v].y() > 0.6f;
  const auto flagged = static_cast<std::size_t>(std::count(flags.begin(), flags.end(), 1));

  core::FusionParams params;
  params.band_width = 0.0;
  params.band_rings = 1;
  const core::FusionResult r =
      core::fuse(head, only_loop(head), body, only_loop(body), params, flags);
  const core::TopologyReport topo = core::check_topology(r.mesh);
  EXPECT_TRUE(topo.clean()) << topo.summary();
  EXPECT_EQ(topo.boundary_edges, 0u);
  EXPECT_EQ(topo.components, 1u);
  EXPECT_EQ(r.mesh.face_count(), 2 * r.mesh.vertex_count() - 4);  // Euler: a closed sphere
  EXPECT_GT(signed_volume(r.mesh), 0.0);                          // outward

  EXPECT_EQ(r.report.f1_vertices, 16u);
  EXPECT_EQ(r.report.f1_faces, 32u);
  EXPECT_EQ(r.report.f2_vertices, 24u);
  EXPECT_EQ(r.report.f2_faces, 48u);
  EXPECT_EQ(r.report.rows, 3u);
  EXPECT_EQ(r.report.vertices_added, 32u);
  EXPECT_EQ(r.mesh.vertex_count(), head.vertex_count() - 16 + body.vertex_count() - 24 + 32);
  EXPECT_EQ(r.report.fc_vertices, 16u + 24u + 32u);
  EXPECT_NEAR(r.report.max_gap, 0.8, 1e-3);

  ASSERT_EQ(r.flags.size(), r.mesh.vertex_count());
  EXPECT_EQ(static_cast<std::size_t>(std::count(r.flags.begin(), r.flags.end(), 1)), flagged);

  const double sag = std::cos(kPi / 16.0);
  for (std::size_t v = r.mesh.vertex_count() - 32; v < r.mesh.vertex_count(); ++v) {
    const core::Vec3f p = r.mesh.positions[v];
    const double radius = std::hypot(p.x(), p.z());
    EXPECT_GE(radius, sag - 1e-4) << v;
    EXPECT_LE(radius, 1.01) << v;  // Taubin smoothing of the 16-gon grows it by 0.6%
    EXPECT_GT(p.y(), -0.55f) << v;
    EXPECT_LT(p.y(), 0.25f) << v;
  }
}

// max_rows = 1 zips the rims directly: no vertex added; band 0 keeps the inputs whole.
TEST(Fusion, ZipperOnlyAddsNoVertex) {
  const TriMesh head = cup(16, 4, 0.0f, 1.0f);
  const TriMesh body = cup(24, 4, -0.3f, -1.3f);
  core::FusionParams p;
  p.band_width = 0.0;
  p.band_rings = 0;
  p.max_rows = 1;
  const core::FusionResult r = core::fuse(head, only_loop(head), body, only_loop(body), p);
  EXPECT_EQ(r.report.vertices_added, 0u);
  EXPECT_EQ(r.report.f1_faces + r.report.f2_faces, 0u);
  EXPECT_EQ(r.mesh.vertex_count(), head.vertex_count() + body.vertex_count());
  EXPECT_EQ(r.report.fc_faces, 16u + 24u);  // a strip between loops of n and m takes n + m
  const core::TopologyReport topo = core::check_topology(r.mesh);
  EXPECT_TRUE(topo.clean()) << topo.summary();
  EXPECT_EQ(topo.boundary_edges, 0u);
}

// The default band: a plane cut. With a width of 0.1 the head's rim is the circle at y = 0.1 (a
// cut through the first row of quads, crossing each quad's two sides and its diagonal: 32 rim
// vertices, the 16 below dropped) and the body's at y = -0.4 (48 rim vertices), a gap of 0.5
// (0.502 at the 16-gon's chords) over a mean rim edge of about 2 pi / 40 = 0.157: round(3.2) = 3
// rows, 2 of min(32, 48) = 32 vertices added, at y = 0.1 - 0.5 / 3 and 0.1 - 1.0 / 3, on the
// cylinder.
TEST(Fusion, BandByPlaneCut) {
  const TriMesh head = cup(16, 4, 0.0f, 1.0f);
  const TriMesh body = cup(24, 4, -0.3f, -1.3f);
  core::FusionParams p;
  p.band_width = 0.1;
  const std::vector<std::uint8_t> flags(head.vertex_count(), 1);  // all the head's vertices
  const core::FusionResult r = core::fuse(head, only_loop(head), body, only_loop(body), p, flags);
  // The flags survive the cut on the 65 head vertices above it (the 32 it adds have none).
  EXPECT_EQ(static_cast<std::size_t>(std::count(r.flags.begin(), r.flags.end(), 1)), 65u);
  EXPECT_TRUE(r.report.head_band_cut);
  EXPECT_TRUE(r.report.body_band_cut);
  EXPECT_EQ(r.report.f1_vertices, 16u);
  EXPECT_EQ(r.report.f2_vertices, 24u);
  EXPECT_NEAR(r.report.max_gap, 0.5, 3e-3);
  EXPECT_EQ(r.report.rows, 3u);
  EXPECT_EQ(r.report.vertices_added, 64u);
  const core::TopologyReport topo = core::check_topology(r.mesh);
  EXPECT_TRUE(topo.clean()) << topo.summary();
  EXPECT_EQ(topo.boundary_edges, 0u);
  EXPECT_EQ(topo.components, 1u);
  for (std::size_t v = r.mesh.vertex_count() - 64; v < r.mesh.vertex_count(); ++v) {
    const core::Vec3f q = r.mesh.positions[v];
    EXPECT_NEAR(std::hypot(q.x(), q.z()), 1.0, 0.03) << v;
    const float row_y = v < r.mesh.vertex_count() - 32 ? 0.1f - 0.5f / 3 : 0.1f - 1.0f / 3;
    EXPECT_NEAR(q.y(), row_y, 0.01f) << v;
  }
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
  p.max_rows = 0;
  EXPECT_THROW((void)core::fuse(head, only_loop(head), body, only_loop(body), p), FusionError);
  const std::vector<std::uint8_t> short_flags(3, 0);
  EXPECT_THROW((void)core::fuse(head, only_loop(head), body, only_loop(body), {}, short_flags),
               FusionError);
}

// The Igea head, decimated to 20k faces, cut at its neck, aligned onto the shipped MakeHuman
// template and fused: closed and clean, few vertices added, and every transition vertex within
// the largest rim gap of a vertex of one of the inputs (the blend stays between them).
TEST(Fusion, IgeaOnTheShippedTemplate) {
  const core::LoadedTemplate tpl = core::load_template(
      config::load_body_template(test::data_path("../../config/bodies/makehuman/makehuman.toml")));
  TriMesh head = core::read_mesh(test::data_path("igea-head.ply"));
  core::SimplifyParams sp;
  sp.target_faces = 20000;
  (void)core::simplify(head, sp);
  const core::PrepareReport prep = core::prepare_head(head, core::head_neck_plane(head));
  (void)core::align_head_to_template(head, prep.neck, tpl.neck);

  const core::FusionResult r = core::fuse(head, prep.neck, tpl.mesh, tpl.neck_loop);
  const core::TopologyReport topo = core::check_topology(r.mesh);
  EXPECT_TRUE(topo.clean()) << topo.summary();
  EXPECT_EQ(topo.boundary_edges, 0u);
  EXPECT_EQ(topo.components, 1u);
  EXPECT_LE(r.report.vertices_added, head.vertex_count() / 20);
  EXPECT_GT(r.report.f1_faces, 0u);
  EXPECT_GT(r.report.f2_faces, 0u);

  for (std::size_t v = r.mesh.vertex_count() - r.report.vertices_added; v < r.mesh.vertex_count();
       ++v) {
    const core::Vec3f p = r.mesh.positions[v];
    float nearest = std::numeric_limits<float>::infinity();
    for (const core::Vec3f& q : head.positions) nearest = std::min(nearest, (q - p).norm());
    for (const core::Vec3f& q : tpl.mesh.positions) nearest = std::min(nearest, (q - p).norm());
    EXPECT_LE(nearest, r.report.max_gap) << v;
  }
}

}  // namespace
}  // namespace booth
