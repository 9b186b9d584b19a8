// SPDX-License-Identifier: Apache-2.0
// The crowd viewer (ui/crowd.hpp): the floor plan's distance field, steering that empties the
// building, the per-frame level choice, SSIM, and a short instanced run. Frame rates are the
// benchmark's business (`booth crowd`), not a test's.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <utility>

#include "booth/config/lod_ladder.hpp"
#include "booth/ui/crowd.hpp"
#include "booth/ui/image.hpp"
#include "booth/ui/renderer.hpp"
#include "test_support.hpp"

namespace {

using booth::ui::CrowdSimulation;
using booth::ui::LodMode;

TEST(Crowd, ChooseLevelBySwitchDistance) {
  const double sw[] = {0.0, 40.0, 100.0};  // the default ladder's
  EXPECT_EQ(booth::ui::choose_level(sw, 0.0, LodMode::kAuto), 0u);
  EXPECT_EQ(booth::ui::choose_level(sw, 39.99, LodMode::kAuto), 0u);
  EXPECT_EQ(booth::ui::choose_level(sw, 40.0, LodMode::kAuto), 1u);
  EXPECT_EQ(booth::ui::choose_level(sw, 99.0, LodMode::kAuto), 1u);
  EXPECT_EQ(booth::ui::choose_level(sw, 250.0, LodMode::kAuto), 2u);
  EXPECT_EQ(booth::ui::choose_level(sw, 250.0, LodMode::kFine), 0u);
}

TEST(Crowd, DistanceFieldFollowsTheCorridor) {
  const booth::ui::FloorPlan plan = booth::ui::teaching_building();
  EXPECT_EQ(plan.rooms.size(), 28u);
  EXPECT_EQ(plan.exits.size(), 3u);
  const CrowdSimulation sim(plan, 0, 1, 1);
  // In the corridor 10 m from the west end: about 10 m to go (cells of 0.5 m, 8 neighbours).
  EXPECT_NEAR(sim.distance_to_exit(-65.0f, 0.0f), 10.0f, 1.0f);
  // Walls and the outside are blocked.
  EXPECT_TRUE(sim.blocked(-60.0f, 2.0f));   // a partition meets the corridor wall
  EXPECT_TRUE(sim.blocked(0.0f, 20.0f));    // outside
  EXPECT_FALSE(sim.blocked(-65.0f, 8.0f));  // inside the first north room
  // From a room's far corner the way goes out through its door: longer than the straight line.
  const float in_room = sim.distance_to_exit(-69.0f, 13.0f);
  EXPECT_GT(in_room, std::hypot(-69.0f + 75.0f, 13.0f));
}

TEST(Crowd, EveryoneGetsOutAndNobodyWalksThroughWalls) {
  const booth::ui::FloorPlan plan = booth::ui::teaching_building();
  CrowdSimulation sim(plan, 300, 2, 7);
  ASSERT_EQ(sim.remaining(), 300u);
  for (const booth::ui::Agent& a : sim.agents()) EXPECT_FALSE(sim.blocked(a.x, a.z));
  // The farthest room is ~45 m of walking from an exit at 1.1-1.5 m/s; allow queues at doors.
  std::size_t steps = 0;
  for (; steps < 30 * 240 && sim.remaining() > 0; ++steps) {
    sim.step(1.0f / 30.0f);
    if (steps % 30 == 0) {
      for (const booth::ui::Agent& a : sim.agents()) {
        if (!a.out) {
          ASSERT_FALSE(sim.blocked(a.x, a.z)) << a.x << "," << a.z;
        }
      }
    }
  }
  EXPECT_EQ(sim.remaining(), 0u) << "after " << steps / 30 << " s";
  std::printf("300 agents out in %.1f s\n", double(steps) / 30.0);
}

TEST(Crowd, SameSeedSameWalk) {
  const booth::ui::FloorPlan plan = booth::ui::teaching_building();
  CrowdSimulation a(plan, 100, 1, 3), b(plan, 100, 1, 3);
  for (int i = 0; i < 60; ++i) {
    a.step(1.0f / 30.0f);
    b.step(1.0f / 30.0f);
  }
  for (std::size_t i = 0; i < 100; ++i) {
    EXPECT_EQ(a.agents()[i].x, b.agents()[i].x);
    EXPECT_EQ(a.agents()[i].z, b.agents()[i].z);
  }
}

TEST(Ssim, IdenticalIsOneAndNoiseIsLess) {
  booth::ui::Image a(32, 32, 100, 100, 100);
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 32; ++x) a.pixel(x, y)[0] = static_cast<std::uint8_t>(8 * ((x + y) % 16));
  }
  EXPECT_DOUBLE_EQ(booth::ui::ssim(a, a, 0, 0, 32, 32), 1.0);
  booth::ui::Image b = a;
  for (int y = 0; y < 32; y += 2) b.pixel(y % 32, y)[1] = 255;
  const double s = booth::ui::ssim(a, b, 0, 0, 32, 32);
  EXPECT_LT(s, 1.0);
  EXPECT_GT(s, 0.5);
  EXPECT_THROW((void)booth::ui::ssim(a, booth::ui::Image(4, 4), 0, 0, 4, 4), std::invalid_argument);
}

// A short instanced run and the switch check on icosphere "agents" (1.7 m tall).
TEST(CrowdRender, RunsAndChecksSwitches) {
  std::unique_ptr<booth::ui::Renderer> r;
  try {
    r = std::make_unique<booth::ui::Renderer>();
  } catch (const booth::ui::NoDisplayError& e) {
    if (booth::test::require_tools()) FAIL() << "no EGL display: " << e.what();
    GTEST_SKIP() << "no EGL display: " << e.what();
  }
  booth::ui::CrowdSet set;
  set.name = "spheres";
  for (const int sub : {3, 2, 1}) {
    booth::core::TriMesh m = booth::test::icosphere(sub);
    for (auto& p : m.positions)
      p = booth::core::Vec3f(0.25f * p.x(), 0.85f * (p.y() + 1.0f), 0.2f * p.z());
    set.levels.push_back(std::move(m));
  }
  set.switch_m = {0.0, 40.0, 100.0};
  const std::vector<booth::ui::CrowdSet> sets{set};
  booth::ui::CrowdRunOptions o;
  o.agents = 200;
  o.frames = 3;
  o.width = 160;
  o.height = 90;
  for (const LodMode mode : {LodMode::kAuto, LodMode::kFine}) {
    o.mode = mode;
    const booth::ui::CrowdRunReport rep =
        booth::ui::run_crowd(*r, sets, booth::ui::teaching_building(), o);
    EXPECT_EQ(rep.frames, 3u);
    EXPECT_GT(rep.fps, 0.0);
    EXPECT_GT(rep.mean_drawn_agents, 0.0);
    ASSERT_EQ(rep.mean_agents_per_level.size(), 3u);
    if (mode == LodMode::kFine) {
      EXPECT_EQ(rep.mean_agents_per_level[1] + rep.mean_agents_per_level[2], 0.0);
      // Every drawn agent at 1,280 faces, plus the building's boxes (12 faces each).
      const double building = rep.mean_triangles - 1280.0 * rep.mean_drawn_agents;
      EXPECT_GT(building, 0.0);
      EXPECT_NEAR(std::remainder(building, 12.0), 0.0, 1e-6);
    } else {
      EXPECT_GT(rep.mean_agents_per_level[1] + rep.mean_agents_per_level[2], 0.0);
    }
  }
  const auto checks = booth::ui::check_switches(*r, sets, 960, 540, 60.0);
  ASSERT_EQ(checks.size(), 2u);
  EXPECT_EQ(checks[0].level, 1u);
  EXPECT_DOUBLE_EQ(checks[0].distance_m, 40.0);
  EXPECT_GT(checks[0].agent_pixels_high, 10);
  for (const auto& c : checks) {
    EXPECT_GT(c.ssim, 0.5);
    EXPECT_LE(c.ssim, 1.0);
  }
  // The LOD builder's check (ladder_switch_check, 540 px high) judges a switch as booth crowd
  // does, wherever the set stands: the same pair moved 3 m aside scores the same.
  booth::config::LodLadder ladder;
  ladder.vertical_fov_deg = 60.0;
  ladder.switch_view_height_px = 540;
  const auto judge = booth::ui::ladder_switch_check(*r, ladder);
  std::vector<booth::core::TriMesh> moved = set.levels;
  for (auto& m : moved) {
    for (auto& p : m.positions) p += booth::core::Vec3f(3.0f, 0.0f, -2.0f);
  }
  for (std::size_t i = 0; i < checks.size(); ++i) {
    const std::size_t l = checks[i].level;
    EXPECT_NEAR(judge(moved[l - 1], moved[l], checks[i].distance_m), checks[i].ssim, 1e-3);
  }
  EXPECT_DOUBLE_EQ(judge(set.levels[0], set.levels[0], 40.0), 1.0);      // the same picture
  EXPECT_LT(judge(set.levels[0], set.levels[2], 10.0), checks[1].ssim);  // a jump shows close up
}

// Back-face culling (draw_order.hpp) changes no pixel of a closed mesh seen from outside, whichever
// way it is wound: the inverted sphere culls its front faces, and draws the same picture.
TEST(CrowdRender, CullingShowsClosedMeshesWhicheverWayTheyAreWound) {
  std::unique_ptr<booth::ui::Renderer> r;
  try {
    r = std::make_unique<booth::ui::Renderer>();
  } catch (const booth::ui::NoDisplayError& e) {
    if (booth::test::require_tools()) FAIL() << "no EGL display: " << e.what();
    GTEST_SKIP() << "no EGL display: " << e.what();
  }
  booth::core::TriMesh sphere = booth::test::icosphere(3);
  booth::core::TriMesh inverted = sphere;
  for (auto& f : inverted.faces) std::swap(f[1], f[2]);
  booth::core::TriMesh open = sphere;  // not culled: a hole
  open.faces.pop_back();
  booth::ui::Scene scene;
  scene.eye = {0.0f, 2.0f, 6.0f};
  scene.target = {0.0f, 1.0f, 0.0f};
  booth::ui::Image img[3];
  const booth::core::TriMesh* meshes[3] = {&sphere, &inverted, &open};
  for (int k = 0; k < 3; ++k) {
    const booth::ui::MeshId id = r->upload_mesh(*meshes[k]);
    scene.batches = {{id, {{-1.2f, 0.0f, 0.0f, 1.0f}, {1.2f, 0.0f, 0.7f, 1.0f}}, {200, 190, 180}}};
    (void)r->draw_scene(scene, 160, 120, &img[k]);
    r->release_mesh(id);
  }
  std::size_t lit = 0, differ = 0;
  for (int y = 0; y < 120; ++y) {
    for (int x = 0; x < 160; ++x) {
      lit += img[0].pixel(x, y)[0] != scene.background.r ? 1 : 0;
      for (int c = 0; c < 3; ++c) {
        differ += std::abs(int(img[0].pixel(x, y)[c]) - int(img[1].pixel(x, y)[c])) > 2 ? 1 : 0;
      }
    }
  }
  // Two spheres of radius 1 about 6.4 m away, 104 px focal length: about 2 x 850 pixels.
  EXPECT_GT(lit, 1500u);
  EXPECT_EQ(differ, 0u);
  // The open sphere (not culled) differs only around its one missing face.
  std::size_t open_differ = 0;
  for (int y = 0; y < 120; ++y) {
    for (int x = 0; x < 160; ++x) {
      open_differ += img[0].pixel(x, y)[1] != img[2].pixel(x, y)[1] ? 1 : 0;
    }
  }
  EXPECT_LT(open_differ, 200u);
}

}  // namespace
