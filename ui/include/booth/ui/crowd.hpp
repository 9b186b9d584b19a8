// SPDX-License-Identifier: Apache-2.0
#pragma once
// The crowd viewer and benchmark (issue 6 section 3; the paper's section 3 evacuation of a teaching
// building, rendered at 22 FPS with LOD against 7.5 FPS all fine).
//
// The scene: agents made from one or more LOD sets walk out of a teaching building (rooms on both
// sides of a long corridor, exits at its ends and one from a middle room), seen by a camera that
// flies along the building. The building's walls are drawn 1 m high (a cut-away, as evacuation
// viewers show it) so that the crowd in the rooms stays visible.
//
// Steering (deterministic, seeded): every agent follows the floor's distance-to-the-nearest-exit
// field (Dijkstra over 0.5 m cells, 8 neighbours, walls grown by the agent's radius) toward the
// neighbouring cell nearest an exit, relaxes its velocity toward that at its own preferred speed
// (1.1-1.5 m/s, time constant 0.5 s), is pushed apart from agents closer than 0.7 m, and slides
// along walls. An agent that reaches an exit leaves the scene.
//
// Walking: a rigged set's agents play its walk (core::walk_cycle), skinned in the vertex shader
// from kWalkPoses poses of the cycle (Renderer::upload_skinned_mesh); each agent is at its own
// phase (its start, plus the metres it walked over the stride), so the crowd steps as it moves.
//
// Drawing: one instanced draw call per (set, level) each frame, one instance buffer upload each,
// nearest level first and the building last; each agent's level chosen per frame from its
// distance to the camera and its set's switch distances (or always LOD0 for "fine"); agents
// outside the view frustum are culled in both modes alike, and so are the back faces of closed
// levels (draw_order.hpp). Nothing is read back unless frames are written.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "booth/config/lod_ladder.hpp"
#include "booth/core/mesh.hpp"
#include "booth/ui/contact_sheet.hpp"
#include "booth/ui/renderer.hpp"

namespace booth::ui {

// An axis-aligned rectangle on the floor (x, z), metres.
struct Rect {
  float x0 = 0, z0 = 0, x1 = 0, z1 = 0;
  [[nodiscard]] bool contains(float x, float z) const {
    return x >= x0 && x <= x1 && z >= z0 && z <= z1;
  }
};

struct FloorPlan {
  Rect bounds;              // the building's inside; outside it is blocked but for the exits
  std::vector<Rect> walls;  // blocked
  std::vector<Rect> exits;  // outside the bounds: reaching one is leaving
  std::vector<Rect> rooms;  // where agents start
};

// A teaching building: a corridor 150 m long and 4 m wide along X, 14 classrooms of 10 x 12 m on
// either side, each with a 2 m door into the corridor; exits at both corridor ends and through the
// north wall of the room at x 0..10. 28 rooms, 3 exits.
[[nodiscard]] FloorPlan teaching_building();

struct Agent {
  float x = 0, z = 0;       // metres
  float vx = 0, vz = 0;     // metres per second
  float heading = 0;        // radians about +Y, 0 facing +Z
  float speed = 1.3f;       // preferred, m/s
  std::uint32_t type = 0;   // which set it is made from
  bool out = false;         // reached an exit
  float walked = 0.0f;      // metres walked so far: where in its stride the agent is
  float gait_start = 0.0f;  // 0..1: the agent's own phase of the walk at the start
};

class CrowdSimulation {
 public:
  // Places `agents` agents in the plan's rooms (uniformly, at least 0.5 m apart where room
  // allows), types assigned in turn over `types`. Throws std::invalid_argument for a plan without
  // exits or rooms, or types == 0.
  CrowdSimulation(const FloorPlan& plan, std::size_t agents, std::size_t types, std::uint64_t seed);

  // Advances by dt seconds (0 < dt <= 0.1). O(agents).
  void step(float dt);

  [[nodiscard]] const std::vector<Agent>& agents() const { return agents_; }
  [[nodiscard]] std::size_t remaining() const;
  [[nodiscard]] bool blocked(float x, float z) const;
  // Metres along the floor to the nearest exit from (x, z); a large value (1e9) where blocked.
  [[nodiscard]] float distance_to_exit(float x, float z) const;

 private:
  [[nodiscard]] int cell(float x, float z) const;  // -1 outside the grid
  float x_min_ = 0, z_min_ = 0;
  int nx_ = 0, nz_ = 0;
  std::vector<float> field_;        // metres to an exit per cell; 1e9 blocked or unreachable
  std::vector<std::uint8_t> exit_;  // per cell: in an exit
  std::vector<Agent> agents_;
};

enum class LodMode { kAuto, kFine };

// The level an agent `distance_m` from the camera is drawn with: the last level whose switch
// distance is at most the distance (kAuto), or 0 (kFine). `switch_m` is non-decreasing, [0] = 0.
[[nodiscard]] std::size_t choose_level(std::span<const double> switch_m, double distance_m,
                                       LodMode mode);

// One agent type: a LOD set's levels standing on the floor (feet at y = 0, LOD0's footprint
// centred on x = z = 0), and the set's switch distances.
struct CrowdSet {
  std::string name;
  std::vector<core::TriMesh> levels;
  std::vector<double> switch_m;
  // A rigged set walks: its skeleton (moved with the levels) and every level's skin.
  std::optional<core::Skeleton> skeleton;
  std::vector<core::SkinWeights> skins;
};

// Poses of the walk a rigged set is drawn in: an agent at phase p of its stride is drawn in pose
// floor(p * kWalkPoses). 24 a cycle of 1.1 s: a pose every 46 ms, finer than a frame at 20 fps.
inline constexpr std::size_t kWalkPoses = 24;
[[nodiscard]] CrowdSet crowd_set(const LoadedSet& set);

struct CameraPose {
  core::Vec3f eye, target;
};
// The camera path at t in [0, 1]: an overview from outside the south wall, `height_m` up and
// `offset_m` south of the corridor, moving from x = -70 to x = 20 while looking at the corridor
// 25 m ahead (the building's evacuation as a supervisor would watch it). How many agents are
// within the fine level's distance, and so the frame rate with LOD, depends on both.
[[nodiscard]] CameraPose crowd_camera(double t, double height_m = 18.0, double offset_m = 40.0);

struct CrowdRunOptions {
  std::size_t agents = 1000;
  std::size_t frames = 120;
  int width = 960;
  int height = 540;
  double fov_y_deg = 60.0;        // the default ladder's camera
  double dt = 1.0 / 30.0;         // simulated seconds per frame
  double camera_height_m = 18.0;  // crowd_camera's
  double camera_offset_m = 40.0;
  std::uint64_t seed = 1;
  LodMode mode = LodMode::kAuto;
  std::filesystem::path out_dir;  // non-empty: every frame as frame-NNNN.png
};

struct CrowdRunReport {
  LodMode mode = LodMode::kAuto;
  std::size_t frames = 0;
  double render_seconds = 0;  // culling, batching, drawing and glFinish, all frames
  double fps = 0;             // frames / render_seconds
  // The process's CPU time over the same spans (the render thread and llvmpipe's rasteriser
  // threads, all frames): the work a frame takes, which other programs on the machine do not
  // change the way they change render_seconds.
  double render_cpu_seconds = 0;
  double simulate_ms_per_frame = 0;
  double mean_triangles = 0;                  // submitted per frame
  double mean_drawn_agents = 0;               // after culling, per frame
  std::vector<double> mean_agents_per_level;  // per frame, over all sets
  std::size_t exited = 0;                     // agents out by the last frame
};

// Runs the scene for options.frames frames. Throws std::invalid_argument for no sets or a set
// without levels, RenderError / PngError as the renderer and write_png do.
[[nodiscard]] CrowdRunReport run_crowd(Renderer& renderer, std::span<const CrowdSet> sets,
                                       const FloorPlan& plan, const CrowdRunOptions& options);

// Whether a level switch shows: one agent (heading 0.5 rad) at level i's switch distance, drawn
// with level i-1 and with level i in a width x height frame at fov_y_deg, compared by SSIM over
// the agent's pixels (the box of both renders' non-background pixels, grown by 3 px).
struct SwitchCheck {
  std::size_t set = 0;
  std::size_t level = 0;  // the coarser of the two
  double distance_m = 0;
  double ssim = 0;
  int agent_pixels_high = 0;
};
[[nodiscard]] std::vector<SwitchCheck> check_switches(Renderer& renderer,
                                                      std::span<const CrowdSet> sets, int width,
                                                      int height, double fov_y_deg);

// One switch as check_switches judges it: `finer` and `coarser` (static, the bind pose), placed as
// crowd_set places a set (by finer's box: centred, feet at y = 0), each drawn alone at
// `distance_m`, the camera at 0.55 of finer's height; the SSIM over the agent's pixels,
// 1 when neither render covers one. `pixels_high`, when given, gets the agent's height on screen.
// Throws as Renderer::draw_scene does.
[[nodiscard]] double switch_ssim(Renderer& renderer, const core::TriMesh& finer,
                                 const core::TriMesh& coarser, double distance_m, int width,
                                 int height, double fov_y_deg, int* pixels_high = nullptr);

// core::LodParams::switch_similarity for `ladder`: switch_ssim in the ladder's view (its
// switch_view_height_px high, 16:9, its vertical field of view). `renderer` must outlive it.
[[nodiscard]] std::function<double(const core::TriMesh&, const core::TriMesh&, double)>
ladder_switch_check(Renderer& renderer, const config::LodLadder& ladder);

}  // namespace booth::ui
