// SPDX-License-Identifier: Apache-2.0
// The simplifier (the paper's 2.2 and Algorithm 1): small exact cases, then the real head scan.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>

#include "booth/core/colour.hpp"
#include "booth/core/masks.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/simplify.hpp"
#include "booth/core/topology.hpp"
#include "test_support.hpp"

// Counting allocations: every operator new of this test program goes through here. (GCC cannot see
// that the replaced new and delete below are a matched pair.)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
static std::atomic<long> g_allocations{0};
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

namespace booth::core {
namespace {

using test::grid;
using test::icosphere;
using test::tetrahedron;

// An icosphere whose vertices are pushed in or out by a seeded random amount: irregular enough
// that no two collapse costs tie exactly.
TriMesh bumpy_sphere(int levels, unsigned seed) {
  TriMesh m = icosphere(levels);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(0.95f, 1.05f);
  for (auto& p : m.positions) p *= d(rng);
  return m;
}

void expect_clean_closed(const TriMesh& m) {
  const TopologyReport t = check_topology(m);
  EXPECT_EQ(t.non_manifold_edges, 0u) << t.summary();
  EXPECT_EQ(t.non_manifold_vertices, 0u) << t.summary();
  EXPECT_EQ(t.duplicate_faces, 0u) << t.summary();
  EXPECT_EQ(t.boundary_edges, 0u) << t.summary();
  EXPECT_EQ(t.inconsistent_edges, 0u) << t.summary();
}

SimplifyParams to_faces(std::size_t n) {
  SimplifyParams p;
  p.target_faces = n;
  return p;
}

TEST(Simplify, TetrahedronCannotGoBelowFourFacesAndSaysSo) {
  TriMesh m = tetrahedron();
  const SimplifyReport r = simplify(m, to_faces(2));
  EXPECT_EQ(r.output_faces, 4u);
  EXPECT_EQ(r.collapses, 0u);
  EXPECT_TRUE(r.stopped_early);
  expect_clean_closed(m);
}

TEST(Simplify, IcosphereReachesItsTargetExactly) {
  // 1280 faces; a collapse on a closed mesh removes two faces, so an even target is exact.
  TriMesh m = icosphere(3);
  ASSERT_EQ(m.face_count(), 1280u);
  const SimplifyReport r = simplify(m, to_faces(200));
  EXPECT_EQ(r.output_faces, 200u);
  EXPECT_EQ(m.face_count(), 200u);
  EXPECT_EQ(r.collapses, 540u);  // (1280 - 200) / 2
  EXPECT_FALSE(r.stopped_early);
  expect_clean_closed(m);
  // Euler: a closed genus-0 mesh with F faces has F/2 + 2 vertices.
  EXPECT_EQ(m.vertex_count(), 102u);
}

TEST(Simplify, RateIsThePapersSimplificationRate) {
  TriMesh m = icosphere(3);  // 1280 faces; rate 0.9 keeps 128
  SimplifyParams p;
  p.rate = 0.9;
  const SimplifyReport r = simplify(m, p);
  EXPECT_EQ(r.target_faces, 128u);
  EXPECT_EQ(r.output_faces, 128u);
}

TEST(Simplify, FlatGridCollapsesWithZeroGeometricError) {
  // A flat square: every interior and every straight-border vertex can go at zero cost; the four
  // corners cannot go without changing the outline, so the end is two triangles, area 1.
  TriMesh m = grid(16);
  const SimplifyReport r = simplify(m, to_faces(2));
  EXPECT_EQ(r.output_faces, 2u);
  EXPECT_DOUBLE_EQ(r.max_cost, 0.0);
  for (const auto& p : m.positions) EXPECT_EQ(p.z(), 0.0f);
  EXPECT_NEAR(surface_area(m), 1.0, 1e-6);
  const Aabb box = bounding_box(m);
  EXPECT_EQ(box.min, Vec3f(0, 0, 0));
  EXPECT_EQ(box.max, Vec3f(1, 1, 0));
  const TopologyReport t = check_topology(m);
  EXPECT_EQ(t.boundary_loops, 1u);
  EXPECT_TRUE(t.clean()) << t.summary();
}

TEST(Simplify, TiltedFlatGridReachesItsTargetInBothOrders) {
  // The flat square turned out of every coordinate plane (and its corners rounded to float): its
  // collapse costs are zero only up to rounding, and 1 - cos can round a hair below zero. The
  // batched passes' limit must not fall below the cost it is scaled from (a negative cost times
  // the slack would, and a pass could then make no progress).
  TriMesh flat = grid(24);
  const Eigen::Matrix3f turn =
      (Eigen::AngleAxisf(0.7f, Vec3f(1, 2, 3).normalized()) * Eigen::Scaling(3.0f)).matrix();
  for (auto& p : flat.positions) p = turn * p + Vec3f(5, -7, 11);
  for (const Order order : {Order::kBatched, Order::kGreedy}) {
    SCOPED_TRACE(order == Order::kBatched ? "batched" : "greedy");
    TriMesh m = flat;
    SimplifyParams p = to_faces(8);
    p.order = order;
    const SimplifyReport r = simplify(m, p);
    EXPECT_EQ(r.output_faces, 8u);
    EXPECT_FALSE(r.stopped_early);
    EXPECT_LT(r.max_cost, 1e-3);  // dimensionless: a collapse that bends costs order 1
    EXPECT_NEAR(surface_area(m), 9.0, 1e-3);
    EXPECT_TRUE(check_topology(m).clean()) << check_topology(m).summary();
  }
}

// Flags the unit square grid's border vertices as locked; returns their positions.
std::vector<Vec3f> lock_border(const TriMesh& m, std::vector<std::uint8_t>& locked) {
  locked.assign(m.vertex_count(), 0);
  std::vector<Vec3f> border;
  for (std::size_t i = 0; i < m.vertex_count(); ++i) {
    const Vec3f& p = m.positions[i];
    if (p.x() == 0 || p.y() == 0 || p.x() == 1 || p.y() == 1) {
      locked[i] = 1;
      border.push_back(p);
    }
  }
  return border;
}

TEST(Simplify, LockedBorderLoopStaysExactlyAsItIs) {
  // A 16 x 16 grid's border has 64 vertices; locked, every one survives at its place.
  TriMesh m = grid(16);
  std::vector<std::uint8_t> locked;
  const std::vector<Vec3f> border = lock_border(m, locked);
  ASSERT_EQ(border.size(), 64u);
  SimplifyParams p = to_faces(10);
  p.locked = locked;
  const SimplifyReport r = simplify(m, p);
  EXPECT_TRUE(r.stopped_early);  // a fan of 62 triangles onto 64 border vertices is the least
  for (const Vec3f& b : border) {
    EXPECT_NE(std::find(m.positions.begin(), m.positions.end(), b), m.positions.end());
  }
  const TopologyReport t = check_topology(m);
  EXPECT_EQ(t.boundary_edges, 64u);
  EXPECT_EQ(t.boundary_loops, 1u);
  EXPECT_TRUE(t.clean()) << t.summary();
}

TEST(Simplify, PreservedRegionWithLargeAKeepsEveryVertex) {
  // Icosphere level 4: 5120 faces, 2562 vertices. A sphere of radius 0.3 around (0, 0, 1) marks a
  // cap; with a = 1000 every one of its vertices must survive while the rest reaches 1000 faces.
  TriMesh m = bumpy_sphere(4, 7);
  config::MaskFile mask;
  config::MaskRegion cap;
  cap.name = "cap";
  cap.shape = config::RegionShape::kSphere;
  cap.center = {0.0, 0.0, 1.0};
  cap.radius = 0.3;
  cap.a = 1000.0;
  mask.regions.push_back(cap);
  const std::vector<float> w = vertex_preserve_weights(m, mask);
  SimplifyParams p = to_faces(1000);
  p.preserve = w;
  const SimplifyReport r = simplify(m, p);
  EXPECT_GT(r.preserved_vertices_in, 50u);
  EXPECT_EQ(r.preserved_vertices_kept, r.preserved_vertices_in);
  EXPECT_EQ(r.output_faces, 1000u);
  expect_clean_closed(m);
}

TEST(Simplify, SameSeedGivesAnIdenticalResult) {
  const TriMesh input = bumpy_sphere(4, 3);
  config::MaskFile mask;
  config::MaskRegion cap;
  cap.name = "cap";
  cap.center = {0.0, 0.0, 1.0};
  cap.radius = 0.5;
  cap.a = 0.5;  // small a: the region simplifies too, in an order rand() decides
  mask.regions.push_back(cap);
  const std::vector<float> w = vertex_preserve_weights(input, mask);
  auto run = [&](std::uint64_t seed) {
    TriMesh m = input;
    SimplifyParams p = to_faces(600);
    p.preserve = w;
    p.seed = seed;
    simplify(m, p);
    return m;
  };
  const TriMesh a = run(11), b = run(11), c = run(12);
  EXPECT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_NE(a.faces, c.faces);  // rand() matters: another seed, another sequence
}

TEST(Simplify, ScaledMeshGivesTheSameCollapseSequence) {
  const TriMesh input = bumpy_sphere(4, 5);
  TriMesh big = input;
  for (auto& p : big.positions) p = (p.cast<double>() * 1000.0).cast<float>();
  TriMesh small = input;
  const SimplifyReport rs = simplify(small, to_faces(500));
  const SimplifyReport rb = simplify(big, to_faces(500));
  EXPECT_EQ(small.faces, big.faces);  // same vertices kept, same faces, same order
  ASSERT_EQ(small.positions.size(), big.positions.size());
  EXPECT_NEAR(rs.max_cost, rb.max_cost, 1e-6 * rs.max_cost);
}

TEST(Simplify, QuadricPlacementKeepsTopologyAndTarget) {
  TriMesh m = bumpy_sphere(4, 9);
  SimplifyParams p = to_faces(800);
  p.placement = Placement::kQuadric;
  const SimplifyReport r = simplify(m, p);
  EXPECT_EQ(r.output_faces, 800u);
  expect_clean_closed(m);
}

TEST(Simplify, CandidatePlacementMovesInteriorVerticesOnly) {
  // Placement::kCandidates: on a closed bumpy sphere it reaches the target with a clean surface
  // and moves some kept vertices off the input's vertex positions (the third candidate is taken);
  // on a grid with a locked border loop, every border vertex stays exactly where it was and the
  // plane stays a plane.
  const TriMesh input = bumpy_sphere(4, 9);
  TriMesh m = input;
  SimplifyParams p = to_faces(800);
  p.placement = Placement::kCandidates;
  const SimplifyReport r = simplify(m, p);
  EXPECT_EQ(r.output_faces, 800u);
  expect_clean_closed(m);
  std::size_t moved = 0;
  for (const Vec3f& q : m.positions) {
    moved += std::find(input.positions.begin(), input.positions.end(), q) == input.positions.end();
  }
  EXPECT_GT(moved, m.positions.size() / 10) << "the edge point was (almost) never chosen";

  TriMesh g = grid(16);
  std::vector<std::uint8_t> locked;
  const std::vector<Vec3f> border = lock_border(g, locked);
  SimplifyParams pg = to_faces(100);
  pg.placement = Placement::kCandidates;
  pg.locked = locked;
  simplify(g, pg);
  for (const Vec3f& b : border) {
    EXPECT_NE(std::find(g.positions.begin(), g.positions.end(), b), g.positions.end());
  }
  for (const Vec3f& q : g.positions) EXPECT_EQ(q.z(), 0.0f);
  const TopologyReport t = check_topology(g);
  EXPECT_EQ(t.boundary_edges, 64u);
  EXPECT_TRUE(t.clean()) << t.summary();
}

TEST(Simplify, TheCollapseLoopAllocatesNothing) {
  // The allocation count of a whole call does not depend on how many collapses it makes: all
  // working memory is sized from the input before the first collapse.
  const TriMesh input = bumpy_sphere(4, 1);
  auto allocations_for = [&](std::size_t target) {
    TriMesh m = input;
    const long before = g_allocations.load();
    simplify(m, to_faces(target));
    return g_allocations.load() - before;
  };
  const long few = allocations_for(5000);  // 60 collapses
  const long many = allocations_for(100);  // 2510 collapses
  EXPECT_EQ(few, many);
}

TEST(Simplify, BothOrdersKeepThePromises) {
  // The default order (batched passes) and the one-at-a-time heap order: each reaches its target
  // exactly with a clean closed surface, allocates nothing in its loop, repeats itself byte for
  // byte, and gives the same collapse sequence for the mesh scaled by 1000.
  const TriMesh input = bumpy_sphere(4, 3);
  for (const Order order : {Order::kBatched, Order::kGreedy}) {
    SCOPED_TRACE(order == Order::kBatched ? "batched" : "greedy");
    auto run = [&](const TriMesh& in, std::size_t target, SimplifyReport* report = nullptr) {
      TriMesh m = in;
      SimplifyParams p = to_faces(target);
      p.order = order;
      const SimplifyReport r = simplify(m, p);
      if (report != nullptr) *report = r;
      return m;
    };
    SimplifyReport r;
    const TriMesh a = run(input, 500, &r);
    EXPECT_EQ(r.output_faces, 500u);
    EXPECT_FALSE(r.stopped_early);
    expect_clean_closed(a);
    if (order == Order::kBatched) {
      // Passes, not one collapse at a time: 2,310 collapses in a few dozen passes at most.
      EXPECT_GT(r.passes, 1u);
      EXPECT_LT(r.passes, 64u);
    } else {
      EXPECT_EQ(r.passes, 0u);
    }
    const TriMesh b = run(input, 500);
    EXPECT_EQ(a.faces, b.faces);
    EXPECT_EQ(a.positions, b.positions);
    TriMesh big = input;
    for (auto& q : big.positions) q = (q.cast<double>() * 1000.0).cast<float>();
    EXPECT_EQ(run(big, 500).faces, a.faces);
    auto allocations_for = [&](std::size_t target) {
      const long before = g_allocations.load();
      TriMesh m = input;
      SimplifyParams p = to_faces(target);
      p.order = order;
      simplify(m, p);
      return g_allocations.load() - before;
    };
    EXPECT_EQ(allocations_for(5000), allocations_for(100));
  }
}

TEST(Simplify, TheOrdersDiffer) {
  // The batched passes are not the heap order under another name: on an irregular sphere they
  // keep other vertices.
  const TriMesh input = bumpy_sphere(4, 4);
  TriMesh a = input, b = input;
  SimplifyParams p = to_faces(800);
  simplify(a, p);
  p.order = Order::kGreedy;
  simplify(b, p);
  EXPECT_EQ(a.face_count(), b.face_count());
  EXPECT_NE(a.positions, b.positions);
}

TEST(Simplify, MemoryBudgetRefusesUpFrontAndSaysHowMuch) {
  TriMesh m = icosphere(4);
  SimplifyParams p = to_faces(100);
  p.memory_budget_bytes = 1 << 10;
  try {
    simplify(m, p);
    FAIL() << "expected MemoryBudgetError";
  } catch (const MemoryBudgetError& e) {
    EXPECT_NE(std::string(e.what()).find("needs"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("budget"), std::string::npos) << e.what();
  }
  EXPECT_EQ(m.face_count(), 5120u);  // untouched
  p.memory_budget_bytes = working_set_bytes(m.vertex_count(), m.face_count());
  EXPECT_NO_THROW(simplify(m, p));
}

TEST(Simplify, BadInputIsRefusedWithTheReason) {
  auto message = [](TriMesh m, SimplifyParams p) {
    try {
      simplify(m, p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  TriMesh three_on_an_edge;
  three_on_an_edge.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  three_on_an_edge.faces = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  EXPECT_NE(message(three_on_an_edge, to_faces(1)).find("more than two faces"), std::string::npos);
  SimplifyParams both = to_faces(10);
  both.rate = 0.5;
  EXPECT_NE(message(icosphere(1), both).find("exactly one"), std::string::npos);
  SimplifyParams bad_rate;
  bad_rate.rate = 1.5;
  EXPECT_NE(message(icosphere(1), bad_rate).find("rate"), std::string::npos);
  std::vector<float> short_weights(3, 1.0f);
  SimplifyParams bad_weights = to_faces(10);
  bad_weights.preserve = short_weights;
  EXPECT_NE(message(icosphere(1), bad_weights).find("3 preserve weights for 42 vertices"),
            std::string::npos);
  TriMesh empty;
  EXPECT_NE(message(empty, to_faces(1)).find("no faces"), std::string::npos);
}

TEST(Simplify, RealHeadScanAtThePapersRate) {
  TriMesh m = read_mesh(test::data_path("igea-head.ply"));
  ASSERT_EQ(m.face_count(), 268686u);
  SimplifyParams p;
  p.rate = 0.9;
  const SimplifyReport r = simplify(m, p);
  EXPECT_EQ(r.target_faces, 26869u);  // round(268686 * 0.1)
  EXPECT_LE(r.output_faces, r.target_faces);
  EXPECT_GE(r.output_faces, r.target_faces - 1);  // closed: two faces a collapse
  EXPECT_FALSE(r.stopped_early);
  expect_clean_closed(m);
  EXPECT_EQ(check_topology(m).components, 1u);
}

}  // namespace
}  // namespace booth::core

namespace booth::core {
namespace {

// A flat grid painted red left of a circle's edge and blue inside it: a colour edge on a flat
// surface, where geometry alone gives every collapse the same (zero) cost.
struct PaintedGrid {
  TriMesh mesh;
  VertexColours colours;
};
PaintedGrid painted_grid() {
  PaintedGrid g{test::grid(48), {}};
  for (const Vec3f& p : g.mesh.positions) {
    const bool inside = (p - Vec3f(0.5f, 0.5f, 0.0f)).norm() < 0.3f;
    g.colours.push_back(inside ? Rgb8{30, 40, 200} : Rgb8{210, 40, 30});
  }
  return g;
}

TEST(SimplifyColour, TheColourTermKeepsAColourEdge) {
  const PaintedGrid g = painted_grid();
  const auto simplified = [&](double weight) {
    TriMesh m = g.mesh;
    SimplifyParams p;
    p.target_faces = 300;
    p.colours = g.colours;
    p.colour_weight = weight;
    (void)simplify(m, p);
    // What the coarse grid shows at each fine vertex, against its own colour.
    return colour_error(g.mesh, g.colours, m, transfer_colours(g.mesh, g.colours, m));
  };
  const ColourError without = simplified(0.0);
  const ColourError with = simplified(1.0);
  // (9.65 without, 5.68 with when written: the edge itself must go at last, at 300 faces.)
  EXPECT_LT(with.mean, 0.75 * without.mean) << "without " << without.mean << ", with " << with.mean;
}

TEST(SimplifyColour, OneColourEverywhereChangesNothing) {
  TriMesh a = bumpy_sphere(3, 7);
  TriMesh b = a;
  SimplifyParams p;
  p.target_faces = 200;
  (void)simplify(a, p);
  const VertexColours grey(b.positions.size(), Rgb8{128, 128, 128});
  p.colours = grey;
  p.colour_weight = 1.0;
  (void)simplify(b, p);
  EXPECT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.positions, b.positions);
}

TEST(SimplifyColour, BadColourInputsAreRefusedBeforeAnyWork) {
  TriMesh m = test::grid(4);
  SimplifyParams p;
  p.target_faces = 10;
  const VertexColours few(3, Rgb8{});
  p.colours = few;
  EXPECT_THROW((void)simplify(m, p), std::invalid_argument);
  const VertexColours all(m.positions.size(), Rgb8{});
  p.colours = all;
  p.colour_weight = -1.0;
  EXPECT_THROW((void)simplify(m, p), std::invalid_argument);
  p.colour_weight = std::numeric_limits<double>::infinity();
  EXPECT_THROW((void)simplify(m, p), std::invalid_argument);
  EXPECT_EQ(m.faces.size(), test::grid(4).faces.size());
}

}  // namespace
}  // namespace booth::core
