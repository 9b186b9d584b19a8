// SPDX-License-Identifier: Apache-2.0
// The crowd viewer: floor plan, steering, per-frame LOD choice, instanced drawing, and the switch
// check. See crowd.hpp for the model.

#include "booth/ui/crowd.hpp"

#include "booth/core/animation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <queue>
#include <stdexcept>
#include <unordered_map>

namespace booth::ui {
namespace {

constexpr float kCell = 0.5f;      // metres
constexpr float kRadius = 0.25f;   // an agent's, for walls
constexpr float kPersonal = 0.7f;  // agents closer than this push apart
constexpr float kRelax = 0.5f;     // seconds to reach the desired velocity
constexpr float kFar = 1e9f;
constexpr double kPi = 3.14159265358979323846;

// splitmix64: a seeded generator whose sequence is the same on every platform (std::
// distributions are not).
struct Random {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  float uniform(float lo, float hi) {
    return lo + (hi - lo) * static_cast<float>(next() >> 40) / static_cast<float>(1 << 24);
  }
};

Rect grown(const Rect& r, float by) {
  return {r.x0 - by, r.z0 - by, r.x1 + by, r.z1 + by};
}

// The building as triangles: a floor slab and every wall as a 1 m high box.
void add_box(core::TriMesh& m, const Rect& r, float y0, float y1) {
  const auto base = static_cast<std::uint32_t>(m.positions.size());
  for (int i = 0; i < 8; ++i) {
    m.positions.emplace_back((i & 1) ? r.x1 : r.x0, (i & 2) ? y1 : y0, (i & 4) ? r.z1 : r.z0);
  }
  const std::uint32_t f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                                  {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.faces.push_back({base + t[0], base + t[1], base + t[2]});
}

core::TriMesh building_mesh(const FloorPlan& plan, bool floor) {
  core::TriMesh m;
  if (floor) {
    add_box(m, plan.bounds, -0.05f, 0.0f);
    for (const Rect& e : plan.exits) add_box(m, e, -0.05f, 0.0f);
  } else {
    for (const Rect& w : plan.walls) add_box(m, w, 0.0f, 1.0f);
  }
  return m;
}

struct Frustum {
  Eigen::Vector3f eye, forward, right, up;
  float tan_v, tan_h;
  // A sphere of `radius` around p is at least partly inside (near/far not tested).
  [[nodiscard]] bool sees(const Eigen::Vector3f& p, float radius) const {
    const Eigen::Vector3f d = p - eye;
    const float z = d.dot(forward);
    if (z < -radius) return false;
    const float slack_v = radius * std::sqrt(1 + tan_v * tan_v);
    const float slack_h = radius * std::sqrt(1 + tan_h * tan_h);
    return std::abs(d.dot(up)) <= z * tan_v + slack_v &&
           std::abs(d.dot(right)) <= z * tan_h + slack_h;
  }
};

Frustum frustum(const CameraPose& pose, double fov_y_deg, double aspect) {
  Frustum f;
  f.eye = pose.eye;
  f.forward = (pose.target - pose.eye).normalized();
  f.right = f.forward.cross(Eigen::Vector3f::UnitY()).normalized();
  f.up = f.right.cross(f.forward);
  f.tan_v = static_cast<float>(std::tan(0.5 * fov_y_deg * kPi / 180.0));
  f.tan_h = f.tan_v * static_cast<float>(aspect);
  return f;
}

const Rgb kPalette[] = {{204, 199, 189}, {170, 190, 210}, {210, 180, 160}, {180, 205, 170}};

}  // namespace

FloorPlan teaching_building() {
  FloorPlan p;
  p.bounds = {-75.0f, -14.0f, 75.0f, 14.0f};
  const float t = 0.1f;  // half a wall's thickness
  for (const float side : {1.0f, -1.0f}) {
    const float zc = 2.0f * side;                  // the corridor wall
    const float zr0 = std::min(zc, 14.0f * side);  // the rooms' extent
    const float zr1 = std::max(zc, 14.0f * side);
    // The corridor wall, broken by one 2 m door per room (at the room's middle).
    float x = -70.0f;
    for (int room = 0; room < 14; ++room) {
      const float mid = -65.0f + 10.0f * float(room);
      p.walls.push_back({x, zc - t, mid - 1.0f, zc + t});
      x = mid + 1.0f;
      p.rooms.push_back({mid - 4.5f, zr0 + 0.5f, mid + 4.5f, zr1 - 0.5f});
    }
    p.walls.push_back({x, zc - t, 70.0f, zc + t});
    // Partitions between rooms, and the solid blocks beside the end halls.
    for (int k = 0; k <= 14; ++k) {
      const float xw = -70.0f + 10.0f * float(k);
      p.walls.push_back({xw - t, zr0, xw + t, zr1});
    }
    p.walls.push_back({-75.0f, zr0, -70.0f, zr1});
    p.walls.push_back({70.0f, zr0, 75.0f, zr1});
  }
  // The outer walls north and south (the north one broken by the middle room's exit).
  p.walls.push_back({-75.0f, -14.0f - t, 75.0f, -14.0f + t});
  p.walls.push_back({-75.0f, 14.0f - t, 4.0f, 14.0f + t});
  p.walls.push_back({6.0f, 14.0f - t, 75.0f, 14.0f + t});
  // Exits: both corridor ends, and the north wall of the room at x 0..10.
  p.exits = {
      {-77.0f, -2.0f, -75.0f, 2.0f}, {75.0f, -2.0f, 77.0f, 2.0f}, {4.0f, 14.0f, 6.0f, 16.0f}};
  return p;
}

CrowdSimulation::CrowdSimulation(const FloorPlan& plan, std::size_t agents, std::size_t types,
                                 std::uint64_t seed) {
  if (plan.exits.empty() || plan.rooms.empty()) {
    throw std::invalid_argument("crowd: the floor plan needs exits and rooms");
  }
  if (types == 0) throw std::invalid_argument("crowd: no agent types");
  Rect all = plan.bounds;
  for (const Rect& e : plan.exits) {
    all = {std::min(all.x0, e.x0), std::min(all.z0, e.z0), std::max(all.x1, e.x1),
           std::max(all.z1, e.z1)};
  }
  x_min_ = all.x0 - kCell;
  z_min_ = all.z0 - kCell;
  nx_ = static_cast<int>(std::ceil((all.x1 - all.x0) / kCell)) + 2;
  nz_ = static_cast<int>(std::ceil((all.z1 - all.z0) / kCell)) + 2;
  const std::size_t n = std::size_t(nx_) * std::size_t(nz_);
  field_.assign(n, kFar);
  exit_.assign(n, 0);
  std::vector<std::uint8_t> free(n, 0);
  for (int j = 0; j < nz_; ++j) {
    for (int i = 0; i < nx_; ++i) {
      const float x = x_min_ + (float(i) + 0.5f) * kCell, z = z_min_ + (float(j) + 0.5f) * kCell;
      const std::size_t c = std::size_t(j) * std::size_t(nx_) + std::size_t(i);
      bool in_exit = false;
      for (const Rect& e : plan.exits) in_exit = in_exit || e.contains(x, z);
      bool ok = in_exit || grown(plan.bounds, -kRadius).contains(x, z);
      for (const Rect& w : plan.walls) ok = ok && !grown(w, kRadius).contains(x, z);
      free[c] = ok ? 1 : 0;
      exit_[c] = in_exit ? 1 : 0;
    }
  }
  // Dijkstra from every exit cell over free cells, 8 neighbours (a diagonal step only where both
  // of its orthogonal cells are free: no corner cutting through a wall's end).
  using Item = std::pair<float, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (std::size_t c = 0; c < n; ++c) {
    if (exit_[c]) {
      field_[c] = 0.0f;
      queue.push({0.0f, static_cast<int>(c)});
    }
  }
  while (!queue.empty()) {
    const auto [d, c] = queue.top();
    queue.pop();
    if (d > field_[std::size_t(c)]) continue;
    const int i = c % nx_, j = c / nx_;
    for (int dj = -1; dj <= 1; ++dj) {
      for (int di = -1; di <= 1; ++di) {
        if (di == 0 && dj == 0) continue;
        const int ii = i + di, jj = j + dj;
        if (ii < 0 || jj < 0 || ii >= nx_ || jj >= nz_) continue;
        const auto at = [&](int a, int b) {
          return std::size_t(b) * std::size_t(nx_) + std::size_t(a);
        };
        if (!free[at(ii, jj)]) continue;
        if (di != 0 && dj != 0 && (!free[at(ii, j)] || !free[at(i, jj)])) continue;
        const float nd = d + kCell * (di != 0 && dj != 0 ? 1.41421356f : 1.0f);
        if (nd < field_[at(ii, jj)]) {
          field_[at(ii, jj)] = nd;
          queue.push({nd, static_cast<int>(at(ii, jj))});
        }
      }
    }
  }

  Random rng{seed};
  agents_.reserve(agents);
  for (std::size_t a = 0; a < agents; ++a) {
    Agent ag;
    ag.type = static_cast<std::uint32_t>(a % types);
    ag.speed = rng.uniform(1.1f, 1.5f);
    ag.heading = rng.uniform(-3.14159f, 3.14159f);
    ag.gait_start = rng.uniform(0.0f, 1.0f);
    // Rejection sampling for a free spot 0.5 m from the others placed so far (up to 20 tries).
    for (int attempt = 0; attempt < 20; ++attempt) {
      const Rect& room = plan.rooms[std::size_t(rng.next() % plan.rooms.size())];
      ag.x = rng.uniform(room.x0, room.x1);
      ag.z = rng.uniform(room.z0, room.z1);
      if (blocked(ag.x, ag.z)) continue;
      bool crowded = false;
      for (std::size_t b = 0; b < agents_.size() && !crowded && agents_.size() < 4000; ++b) {
        const float dx = agents_[b].x - ag.x, dz = agents_[b].z - ag.z;
        crowded = dx * dx + dz * dz < 0.25f;
      }
      if (!crowded) break;
    }
    agents_.push_back(ag);
  }
}

int CrowdSimulation::cell(float x, float z) const {
  const int i = static_cast<int>(std::floor((x - x_min_) / kCell));
  const int j = static_cast<int>(std::floor((z - z_min_) / kCell));
  if (i < 0 || j < 0 || i >= nx_ || j >= nz_) return -1;
  return j * nx_ + i;
}

bool CrowdSimulation::blocked(float x, float z) const {
  const int c = cell(x, z);
  return c < 0 || field_[std::size_t(c)] >= kFar;
}

float CrowdSimulation::distance_to_exit(float x, float z) const {
  const int c = cell(x, z);
  return c < 0 ? kFar : field_[std::size_t(c)];
}

std::size_t CrowdSimulation::remaining() const {
  return static_cast<std::size_t>(
      std::count_if(agents_.begin(), agents_.end(), [](const Agent& a) { return !a.out; }));
}

void CrowdSimulation::step(float dt) {
  dt = std::clamp(dt, 1e-4f, 0.1f);
  // Neighbours through a hash of 1 m buckets.
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> buckets;
  // (z through int32 first: a negative float converted straight to an unsigned type is undefined
  // behaviour, which clang's UBSan caught; through int32 it wraps as intended.)
  const auto key = [](float x, float z) {
    return (std::int64_t(std::floor(x)) << 32) ^
           std::int64_t(std::uint32_t(std::int32_t(std::floor(z))));
  };
  for (std::uint32_t a = 0; a < agents_.size(); ++a) {
    if (!agents_[a].out) buckets[key(agents_[a].x, agents_[a].z)].push_back(a);
  }
  std::vector<Agent> next = agents_;
  for (std::uint32_t a = 0; a < agents_.size(); ++a) {
    const Agent& ag = agents_[a];
    if (ag.out) continue;
    // Toward the neighbouring cell nearest an exit.
    const int c = cell(ag.x, ag.z);
    float best = c >= 0 ? field_[std::size_t(c)] : kFar;
    float dx = 0, dz = 0;
    if (c >= 0) {
      const int i = c % nx_, j = c / nx_;
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          const int ii = i + di, jj = j + dj;
          if (ii < 0 || jj < 0 || ii >= nx_ || jj >= nz_) continue;
          const float f = field_[std::size_t(jj) * std::size_t(nx_) + std::size_t(ii)];
          if (f < best) {
            best = f;
            dx = float(di);
            dz = float(dj);
          }
        }
      }
    }
    const float len = std::sqrt(dx * dx + dz * dz);
    const float want_x = len > 0 ? dx / len * ag.speed : 0.0f;
    const float want_z = len > 0 ? dz / len * ag.speed : 0.0f;
    float ax = (want_x - ag.vx) / kRelax, az = (want_z - ag.vz) / kRelax;
    // Pushed apart by everyone within kPersonal.
    for (int bj = -1; bj <= 1; ++bj) {
      for (int bi = -1; bi <= 1; ++bi) {
        const auto it = buckets.find(key(ag.x + float(bi), ag.z + float(bj)));
        if (it == buckets.end()) continue;
        for (const std::uint32_t b : it->second) {
          if (b == a) continue;
          const float rx = ag.x - agents_[b].x, rz = ag.z - agents_[b].z;
          const float d = std::sqrt(rx * rx + rz * rz);
          if (d >= kPersonal) continue;
          const float push = 4.0f * (kPersonal - d) / kPersonal;
          // Two agents on one spot separate along a direction fixed by their numbers.
          const float ux = d > 1e-4f ? rx / d : (a < b ? 1.0f : -1.0f);
          const float uz = d > 1e-4f ? rz / d : 0.0f;
          ax += push * ux;
          az += push * uz;
        }
      }
    }
    Agent& n = next[a];
    n.vx = ag.vx + ax * dt;
    n.vz = ag.vz + az * dt;
    const float v = std::sqrt(n.vx * n.vx + n.vz * n.vz);
    if (v > 2.0f) {
      n.vx *= 2.0f / v;
      n.vz *= 2.0f / v;
    }
    // Slide along walls: the whole step, else along x, else along z, else stop.
    const float x1 = ag.x + n.vx * dt, z1 = ag.z + n.vz * dt;
    if (!blocked(x1, z1)) {
      n.x = x1;
      n.z = z1;
    } else if (!blocked(x1, ag.z)) {
      n.x = x1;
      n.vz = 0;
    } else if (!blocked(ag.x, z1)) {
      n.z = z1;
      n.vx = 0;
    } else {
      n.vx = n.vz = 0;
    }
    n.walked = ag.walked + std::hypot(n.x - ag.x, n.z - ag.z);
    if (n.vx * n.vx + n.vz * n.vz > 0.01f) n.heading = std::atan2(n.vx, n.vz);
    const int nc = cell(n.x, n.z);
    n.out = nc >= 0 && exit_[std::size_t(nc)] != 0;
  }
  agents_ = std::move(next);
}

std::size_t choose_level(std::span<const double> switch_m, double distance_m, LodMode mode) {
  if (mode == LodMode::kFine || switch_m.empty()) return 0;
  std::size_t level = 0;
  for (std::size_t i = 1; i < switch_m.size(); ++i) {
    if (distance_m >= switch_m[i]) level = i;
  }
  return level;
}

CrowdSet crowd_set(const LoadedSet& set) {
  CrowdSet out;
  out.name = set.manifest.set_id;
  if (set.meshes.empty()) return out;
  const core::Aabb box = core::bounding_box(set.meshes[0]);
  const core::Vec3f shift(-0.5f * (box.min.x() + box.max.x()), -box.min.y(),
                          -0.5f * (box.min.z() + box.max.z()));
  for (std::size_t i = 0; i < set.meshes.size(); ++i) {
    core::TriMesh m = set.meshes[i];
    for (core::Vec3f& p : m.positions) p += shift;
    out.levels.push_back(std::move(m));
    out.switch_m.push_back(i < set.manifest_levels.size() ? set.manifest_levels[i].switch_distance_m
                                                          : 0.0);
  }
  if (set.skeleton) {
    out.skeleton = *set.skeleton;
    for (core::Joint& j : out.skeleton->joints) j.position += shift.cast<double>();
    out.skins = set.skins;
  }
  return out;
}

CameraPose crowd_camera(double t, double height_m, double offset_m) {
  t = std::clamp(t, 0.0, 1.0);
  const float x = static_cast<float>(-70.0 + 90.0 * t);
  return {{x, static_cast<float>(height_m), static_cast<float>(-offset_m)},
          {x + 25.0f, 0.0f, 0.0f}};
}

namespace {

// Every level of a set on the GPU: skinned in kWalkPoses poses of its walk when it is rigged
// (`stride_m` then its walk's stride), else static (`stride_m` 0).
std::vector<MeshId> upload_levels(Renderer& renderer, const CrowdSet& set, float& stride_m) {
  std::vector<MeshId> ids;
  stride_m = 0.0f;
  if (!set.skeleton || set.skins.size() != set.levels.size()) {
    for (const core::TriMesh& m : set.levels) ids.push_back(renderer.upload_mesh(m));
    return ids;
  }
  const core::AnimationClip walk = core::walk_cycle(*set.skeleton);
  std::vector<Eigen::Matrix4f> poses;
  for (std::size_t k = 0; k < kWalkPoses; ++k) {
    const double t = walk.duration_s * static_cast<double>(k) / static_cast<double>(kWalkPoses);
    const std::vector<Eigen::Matrix4f> m = core::skinning_matrices(*set.skeleton, walk, t);
    poses.insert(poses.end(), m.begin(), m.end());
  }
  for (std::size_t l = 0; l < set.levels.size(); ++l) {
    const SkinnedUpload skin{&set.skins[l], set.skeleton->size(), poses};
    ids.push_back(renderer.upload_skinned_mesh(set.levels[l], skin));
  }
  stride_m = static_cast<float>(walk.stride_m);
  return ids;
}

// The pose an agent is drawn in: its place in the stride (0 for a static set).
float walk_pose(const Agent& a, float stride_m) {
  if (stride_m <= 0.0f) return 0.0f;
  const float phase = a.gait_start + a.walked / stride_m;
  const float frac = phase - std::floor(phase);
  return std::min(std::floor(frac * float(kWalkPoses)), float(kWalkPoses - 1));
}

}  // namespace

CrowdRunReport run_crowd(Renderer& renderer, std::span<const CrowdSet> sets, const FloorPlan& plan,
                         const CrowdRunOptions& o) {
  if (sets.empty()) throw std::invalid_argument("crowd: no LOD sets");
  std::size_t max_levels = 0;
  for (const CrowdSet& s : sets) {
    if (s.levels.empty()) throw std::invalid_argument("crowd: set " + s.name + " has no levels");
    max_levels = std::max(max_levels, s.levels.size());
  }
  // Upload once: the building (floor, walls) and every level of every set.
  const MeshId floor = renderer.upload_mesh(building_mesh(plan, true));
  const MeshId walls = renderer.upload_mesh(building_mesh(plan, false));
  std::vector<std::vector<MeshId>> ids(sets.size());
  std::vector<std::vector<float>> radius(sets.size());  // bounding sphere about the mid-height
  std::vector<float> mid_height(sets.size());
  std::vector<float> stride_m(sets.size(), 0.0f);  // 0: a static set
  for (std::size_t s = 0; s < sets.size(); ++s) {
    const core::Aabb box = core::bounding_box(sets[s].levels[0]);
    mid_height[s] = 0.5f * box.max.y();
    ids[s] = upload_levels(renderer, sets[s], stride_m[s]);
    radius[s].assign(sets[s].levels.size(), 0.5f * box.diagonal());
  }
  if (!o.out_dir.empty()) std::filesystem::create_directories(o.out_dir);

  CrowdSimulation sim(plan, o.agents, sets.size(), o.seed);
  CrowdRunReport report;
  report.mode = o.mode;
  report.mean_agents_per_level.assign(max_levels, 0.0);
  using Clock = std::chrono::steady_clock;
  Clock::duration render_time{}, simulate_time{};
  Scene scene;
  scene.fov_y_deg = o.fov_y_deg;
  scene.far_m = 400.0;
  // One frame's scene: every agent in the view frustum at the level its distance calls for,
  // nearest level first and the building last (front to back: the floor's pixels under the
  // agents then fail the depth test instead of being shaded twice).
  std::vector<std::vector<Batch>> per(sets.size());
  std::vector<double> per_level(max_levels);
  const auto build_scene = [&](std::size_t f) {
    const CameraPose pose = crowd_camera(o.frames > 1 ? double(f) / double(o.frames - 1) : 0.0,
                                         o.camera_height_m, o.camera_offset_m);
    scene.eye = pose.eye;
    scene.target = pose.target;
    const Frustum view = frustum(pose, o.fov_y_deg, double(o.width) / double(o.height));
    for (std::size_t s = 0; s < sets.size(); ++s) {
      per[s].clear();
      for (std::size_t l = 0; l < sets[s].levels.size(); ++l) {
        per[s].push_back({ids[s][l], {}, kPalette[s % std::size(kPalette)]});
      }
    }
    std::fill(per_level.begin(), per_level.end(), 0.0);
    for (const Agent& a : sim.agents()) {
      if (a.out) continue;
      const Eigen::Vector3f centre(a.x, mid_height[a.type], a.z);
      if (!view.sees(centre, radius[a.type][0])) continue;
      const double d = (centre - pose.eye).norm();
      const std::size_t level = choose_level(sets[a.type].switch_m, d, o.mode);
      per[a.type][level].instances.push_back(
          {a.x, a.z, a.heading, 1.0f, walk_pose(a, stride_m[a.type])});
      per_level[level] += 1.0;
    }
    scene.batches.clear();
    for (std::size_t l = 0; l < max_levels; ++l) {
      for (auto& batches : per) {
        if (l < batches.size()) scene.batches.push_back(std::move(batches[l]));
      }
    }
    scene.batches.push_back({walls, {Instance{}}, Rgb{150, 140, 128}});
    scene.batches.push_back({floor, {Instance{}}, Rgb{92, 96, 104}});
  };
  // An untimed first frame: llvmpipe compiles the shaders' code for the state at the first draw
  // (tens of milliseconds), which would otherwise count against whichever mode runs first.
  build_scene(0);
  (void)renderer.draw_scene(scene, o.width, o.height, nullptr);
  std::clock_t cpu_time = 0;
  for (std::size_t f = 0; f < o.frames; ++f) {
    const auto t0 = Clock::now();
    sim.step(static_cast<float>(o.dt));
    const auto t1 = Clock::now();
    const std::clock_t c1 = std::clock();
    build_scene(f);
    Image frame;
    const SceneStats stats =
        renderer.draw_scene(scene, o.width, o.height, o.out_dir.empty() ? nullptr : &frame);
    const auto t2 = Clock::now();
    cpu_time += std::clock() - c1;
    if (!o.out_dir.empty()) {
      char name[32];
      std::snprintf(name, sizeof name, "frame-%04zu.png", f);
      write_png(o.out_dir / name, frame);
    }
    simulate_time += t1 - t0;
    render_time += t2 - t1;
    for (std::size_t l = 0; l < max_levels; ++l) report.mean_agents_per_level[l] += per_level[l];
    report.mean_triangles += double(stats.triangles);
    report.mean_drawn_agents += double(stats.instances - 2);  // less the floor and the walls
  }
  for (const auto& per_set : ids) {
    for (const MeshId id : per_set) renderer.release_mesh(id);
  }
  renderer.release_mesh(floor);
  renderer.release_mesh(walls);
  const double frames = double(std::max<std::size_t>(1, o.frames));
  report.frames = o.frames;
  report.render_seconds = std::chrono::duration<double>(render_time).count();
  report.render_cpu_seconds = double(cpu_time) / double(CLOCKS_PER_SEC);
  report.fps = report.render_seconds > 0 ? double(o.frames) / report.render_seconds : 0.0;
  report.simulate_ms_per_frame =
      std::chrono::duration<double, std::milli>(simulate_time).count() / frames;
  report.mean_triangles /= frames;
  report.mean_drawn_agents /= frames;
  for (double& n : report.mean_agents_per_level) n /= frames;
  report.exited = sim.agents().size() - sim.remaining();
  return report;
}

namespace {

// A mesh on the GPU for one scope.
struct UploadedMesh {
  UploadedMesh(Renderer& r, const core::TriMesh& mesh) : renderer(r), id(r.upload_mesh(mesh)) {}
  ~UploadedMesh() { renderer.release_mesh(id); }
  UploadedMesh(const UploadedMesh&) = delete;
  UploadedMesh& operator=(const UploadedMesh&) = delete;
  Renderer& renderer;
  MeshId id;
};

// The box of the pixels that are not the background in either image; x1 < 0 when there is none.
struct PixelBox {
  int x0, y0, x1, y1;
};
PixelBox covered_pixels(const Image (&img)[2], Rgb bg) {
  PixelBox b{img[0].width, img[0].height, -1, -1};
  for (int y = 0; y < img[0].height; ++y) {
    for (int x = 0; x < img[0].width; ++x) {
      for (const Image& i : img) {
        const std::uint8_t* p = i.pixel(x, y);
        if (p[0] == bg.r && p[1] == bg.g && p[2] == bg.b) continue;
        b.x0 = std::min(b.x0, x);
        b.y0 = std::min(b.y0, y);
        b.x1 = std::max(b.x1, x);
        b.y1 = std::max(b.y1, y);
      }
    }
  }
  return b;
}

}  // namespace

double switch_ssim(Renderer& renderer, const core::TriMesh& finer, const core::TriMesh& coarser,
                   double distance_m, int width, int height, double fov_y_deg, int* pixels_high) {
  // Placed as crowd_set places a set, by the finer one: centred, its feet at y = 0.
  const core::Aabb box = core::bounding_box(finer);
  const core::Vec3f shift(-0.5f * (box.min.x() + box.max.x()), -box.min.y(),
                          -0.5f * (box.min.z() + box.max.z()));
  core::TriMesh placed[2] = {finer, coarser};
  for (core::TriMesh& m : placed) {
    for (core::Vec3f& p : m.positions) p += shift;
  }
  Scene scene;
  scene.fov_y_deg = fov_y_deg;
  const float h = box.max.y() - box.min.y();
  const auto d = static_cast<float>(distance_m);
  scene.eye = {0.0f, 0.55f * h, d};
  scene.target = {0.0f, 0.55f * h, 0.0f};
  scene.near_m = std::max(0.05, distance_m - 2.0 * h - 1.0);
  scene.far_m = distance_m + 2.0 * h + 1.0;
  Image img[2];
  for (int k = 0; k < 2; ++k) {
    const UploadedMesh mesh(renderer, placed[k]);
    scene.batches = {{mesh.id, {Instance{0.0f, 0.0f, 0.5f, 1.0f}}, kPalette[0]}};
    (void)renderer.draw_scene(scene, width, height, &img[k]);
  }
  const PixelBox b = covered_pixels(img, scene.background);
  if (pixels_high != nullptr) *pixels_high = b.x1 < 0 ? 0 : b.y1 - b.y0 + 1;
  if (b.x1 < 0) return 1.0;  // not a pixel of it: nothing to see switch
  return ssim(img[0], img[1], b.x0 - 3, b.y0 - 3, b.x1 + 4, b.y1 + 4);
}

std::function<double(const core::TriMesh&, const core::TriMesh&, double)> ladder_switch_check(
    Renderer& renderer, const config::LodLadder& ladder) {
  const int height = ladder.switch_view_height_px;
  const int width = (height * 16 + 8) / 9;
  const double fov = ladder.vertical_fov_deg;
  return [&renderer, width, height, fov](const core::TriMesh& finer, const core::TriMesh& coarser,
                                         double distance_m) {
    return switch_ssim(renderer, finer, coarser, distance_m, width, height, fov);
  };
}

std::vector<SwitchCheck> check_switches(Renderer& renderer, std::span<const CrowdSet> sets,
                                        int width, int height, double fov_y_deg) {
  std::vector<SwitchCheck> out;
  for (std::size_t s = 0; s < sets.size(); ++s) {
    const CrowdSet& set = sets[s];
    for (std::size_t l = 1; l < set.levels.size(); ++l) {
      const double d = set.switch_m[l];
      if (!(d > 0.0)) continue;
      SwitchCheck c;
      c.set = s;
      c.level = l;
      c.distance_m = d;
      c.ssim = switch_ssim(renderer, set.levels[l - 1], set.levels[l], d, width, height, fov_y_deg,
                           &c.agent_pixels_high);
      out.push_back(c);
    }
  }
  return out;
}

}  // namespace booth::ui
