// SPDX-License-Identifier: Apache-2.0
#include "booth/core/lod.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "booth/core/masks.hpp"
#include "booth/core/topology.hpp"

namespace booth::core {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// For each vertex of `after` (simplify's output), its index in `before`. simplify() keeps the
// survivors in their input order, and halfedge collapse keeps their positions exactly, so one
// forward walk finds them; a survivor not found means that contract broke (an internal error).
std::vector<std::uint32_t> survivors(const std::vector<Vec3f>& before,
                                     const std::vector<Vec3f>& after) {
  std::vector<std::uint32_t> out(after.size());
  std::size_t i = 0;
  for (std::size_t j = 0; j < after.size(); ++j) {
    while (i < before.size() && before[i] != after[j]) ++i;
    if (i == before.size()) {
      throw std::logic_error("lod: simplify moved or reordered vertex " + std::to_string(j) +
                             "; the preserve weights cannot follow it");
    }
    out[j] = static_cast<std::uint32_t>(i++);
  }
  return out;
}

// A level's starting point in the chain: the level before, its vertices' input vertices, and
// per vertex the preserve weights and lock flags for this level (empty: none).
struct ChainInput {
  const TriMesh& mesh;
  const std::vector<std::uint32_t>& origin;
  const std::vector<float>& weights;
  const std::vector<std::uint8_t>& locks;
  const std::vector<Rgb8>& colours;
};

// One step down the chain: the level made, its vertices' input vertices, the simplifier's report.
struct ChainStep {
  TriMesh mesh;
  std::vector<std::uint32_t> origin;
  SimplifyReport report;
};

ChainStep simplify_step(const ChainInput& from, std::size_t target_faces, const LodParams& params) {
  SimplifyParams sp;
  sp.target_faces = target_faces;
  sp.curvature_weight = params.curvature_weight;
  sp.max_normal_change_deg = params.max_normal_change_deg;
  sp.placement = Placement::kHalfedge;  // the levels nest only if survivors stay put
  sp.preserve = from.weights;
  sp.locked = from.locks;
  sp.colours = from.colours;
  sp.colour_weight = params.colour_weight;
  sp.seed = params.seed;
  sp.memory_budget_bytes = params.memory_budget_bytes;
  ChainStep step;
  step.mesh = from.mesh;
  step.report = simplify(step.mesh, sp);
  const std::vector<std::uint32_t> kept = survivors(from.mesh.positions, step.mesh.positions);
  step.origin.resize(kept.size());
  for (std::size_t v = 0; v < kept.size(); ++v) step.origin[v] = from.origin[kept[v]];
  return step;
}

// The level-switch check (LodParams::switch_similarity): `step` as it is when it looks enough
// like the level before at `distance_m`, else made again with a quarter more faces at a time
// (fewer than the level before's) until it does; the most alike of those tried when none does.
// Records the similarity and, when raised, the ladder's target in `level`.
ChainStep hold_switch(const ChainInput& from, ChainStep step, double threshold, double distance_m,
                      const LodParams& params, LodLevel& level) {
  double best = params.switch_similarity(from.mesh, step.mesh, distance_m);
  const std::size_t target = step.report.target_faces;
  std::size_t faces = target;
  for (int raise = 0; best < threshold && raise < kMaxSwitchRaises; ++raise) {
    faces += std::max<std::size_t>(1, faces / 4);
    if (faces >= from.mesh.faces.size()) break;
    ChainStep more = simplify_step(from, faces, params);
    const double s = params.switch_similarity(from.mesh, more.mesh, distance_m);
    if (s > best) {
      best = s;
      step = std::move(more);
      level.raised_from_faces = target;
    }
  }
  level.switch_similarity = best;
  return step;
}

}  // namespace

LodError measure_lod_error(const TriMesh& mesh, const TriMesh& reference,
                           const TriangleBvh& reference_bvh, double diagonal,
                           const SurfaceDistanceParams& params) {
  const TriangleBvh bvh(mesh);
  const SurfaceDistance d = surface_distance(mesh, bvh, reference, reference_bvh, params);
  LodError e;
  e.rms_m = d.rms;
  e.max_m = d.max;
  e.samples = d.a_to_b.samples + d.b_to_a.samples;
  if (diagonal > 0.0) {
    e.rms_percent = 100.0 * d.rms / diagonal;
    e.max_percent = 100.0 * d.max / diagonal;
  }
  return e;
}

namespace {

// LodSet::switches_hold and switch_problems from the levels' measured similarities.
void note_switches(const config::LodLadder& ladder, LodSet& set) {
  if (!ladder.switch_ssim) return;
  for (std::size_t i = 1; i < set.levels.size(); ++i) {
    const LodLevel& l = set.levels[i];
    if (!l.switch_similarity || *l.switch_similarity >= *ladder.switch_ssim) continue;
    set.switches_hold = false;
    set.switch_problems += (set.switch_problems.empty() ? "" : "; ") + std::string("level ") +
                           std::to_string(i) + " (" + l.name + ") looks " +
                           std::to_string(*l.switch_similarity) + " alike at " +
                           std::to_string(l.switch_distance_m) + " m, under the ladder's " +
                           std::to_string(*ladder.switch_ssim);
  }
}

// A level's texture size: max_size at screen coverage 1, in proportion below (see lod.hpp).
int level_texture_size(double screen_coverage, int max_size) {
  const auto wanted =
      static_cast<unsigned>(std::ceil(std::clamp(screen_coverage, 0.0, 1.0) * max_size));
  return std::clamp(static_cast<int>(std::bit_ceil(std::max(wanted, 1u))),
                    std::min(kMinLevelTexture, max_size), max_size);
}

// Each level's atlas and its texture, baked from the input's colours (the finest there are).
void bake_level_textures(const TriMesh& input, const TriangleBvh& input_bvh,
                         std::span<const Rgb8> colours, int max_size, LodSet& set) {
  for (LodLevel& level : set.levels) {
    const auto t0 = Clock::now();
    const std::vector<float> weights = colour_detail_weights(level.mesh, input, input_bvh, colours);
    AtlasParams atlas;
    atlas.size = level_texture_size(level.screen_coverage, max_size);
    atlas.grow_to_fit = true;
    atlas.face_weight = weights;
    level.atlas = make_uv_atlas(level.mesh, atlas);
    level.texture = bake_colour_texture(level.mesh, level.atlas, input, input_bvh, colours);
    level.texture_ms = ms_since(t0);
  }
}

// The input as the simplifier takes it (simplify.hpp), checked before the first level: a level
// that needs no collapse would otherwise carry a mesh that no coarser level can be made from.
void check_input_surface(const TriMesh& input) {
  const std::size_t nv = input.positions.size();
  for (std::size_t f = 0; f < input.faces.size(); ++f) {
    for (const std::uint32_t v : input.faces[f]) {
      if (v >= nv) {
        throw std::invalid_argument("lod: face " + std::to_string(f) + " references vertex " +
                                    std::to_string(v) + ", but the mesh has " + std::to_string(nv) +
                                    " vertices");
      }
    }
  }
  const TopologyReport t = check_topology(input);
  const bool repeats_vertex =
      std::any_of(input.faces.begin(), input.faces.end(),
                  [](const Face& f) { return f[0] == f[1] || f[1] == f[2] || f[0] == f[2]; });
  if (t.non_manifold_edges > 0 || t.non_manifold_vertices > 0 || t.duplicate_faces > 0 ||
      t.inconsistent_edges > 0 || repeats_vertex) {
    throw std::invalid_argument("lod: the mesh is not a clean surface (" + t.summary() +
                                "): repair it first (`booth clean`)");
  }
  const double area = surface_area(input);
  if (!(area > 0.0) || !std::isfinite(area)) {
    throw std::invalid_argument("lod: the mesh has zero or non-finite surface area");
  }
}

}  // namespace

LodSet build_lod_set(const TriMesh& input, const config::LodLadder& ladder,
                     const LodParams& params) {
  const auto t_start = Clock::now();
  if (ladder.levels.empty()) throw std::invalid_argument("lod: the ladder has no levels");
  if (input.faces.empty()) throw std::invalid_argument("lod: the mesh has no faces");
  check_input_surface(input);
  const std::size_t nv = input.positions.size();
  if (!params.preserve.empty() && params.preserve.size() != nv) {
    throw std::invalid_argument("lod: " + std::to_string(params.preserve.size()) +
                                " preserve weights for " + std::to_string(nv) + " vertices");
  }
  if (!params.locked.empty() && params.locked.size() != nv) {
    throw std::invalid_argument("lod: " + std::to_string(params.locked.size()) +
                                " lock flags for " + std::to_string(nv) + " vertices");
  }

  if (!params.skin.empty() && params.skin.size() != nv) {
    throw std::invalid_argument("lod: " + std::to_string(params.skin.size()) + " skins for " +
                                std::to_string(nv) + " vertices");
  }
  if (!params.colours.empty() && params.colours.size() != nv) {
    throw std::invalid_argument("lod: " + std::to_string(params.colours.size()) + " colours for " +
                                std::to_string(nv) + " vertices");
  }
  if (params.max_texture_size != 0 &&
      (params.max_texture_size < 16 || params.max_texture_size > 8192)) {
    throw std::invalid_argument("lod: max_texture_size " + std::to_string(params.max_texture_size) +
                                ": must be 0 (no textures) or 16 to 8192");
  }

  LodSet set;
  set.input_faces = input.faces.size();
  set.input_vertices = input.positions.size();

  // The mesh being simplified and, per vertex, its vertex in the input.
  TriMesh current = input;
  std::vector<std::uint32_t> origin(nv);
  for (std::uint32_t v = 0; v < nv; ++v) origin[v] = v;

  for (std::size_t i = 0; i < ladder.levels.size(); ++i) {
    const config::LodLadderLevel& spec = ladder.levels[i];
    LodLevel level;
    level.name = spec.name;
    level.target_faces = spec.faces;
    level.switch_distance_m = spec.switch_distance_m;
    level.screen_coverage = config::screen_coverage(ladder, spec.switch_distance_m);
    level.a = spec.a;

    std::vector<float> weights;
    if (!params.preserve.empty()) {
      weights.resize(current.positions.size());
      for (std::size_t v = 0; v < weights.size(); ++v) {
        const float w = params.preserve[origin[v]];
        weights[v] = (w >= 0.0f && spec.a) ? static_cast<float>(*spec.a) : w;
      }
    }
    std::vector<std::uint8_t> locks;
    if (!params.locked.empty()) {
      locks.resize(current.positions.size());
      for (std::size_t v = 0; v < locks.size(); ++v) locks[v] = params.locked[origin[v]];
    }

    std::vector<Rgb8> colours;
    if (!params.colours.empty()) {
      colours.reserve(current.positions.size());
      for (const std::uint32_t o : origin) colours.push_back(params.colours[o]);
    }

    const auto t0 = Clock::now();
    if (spec.faces && *spec.faces < current.faces.size()) {
      const ChainInput from{current, origin, weights, locks, colours};
      ChainStep step = simplify_step(from, *spec.faces, params);
      if (i > 0 && ladder.switch_ssim && params.switch_similarity) {
        step = hold_switch(from, std::move(step), *ladder.switch_ssim, spec.switch_distance_m,
                           params, level);
      }
      level.simplify = step.report;
      level.simplified = true;
      current = std::move(step.mesh);
      origin = std::move(step.origin);
    }
    level.build_ms = ms_since(t0);
    if (!params.preserve.empty()) {
      for (std::uint32_t o : origin) level.preserved_vertices += params.preserve[o] >= 0.0f;
    }
    level.mesh = current;
    if (!params.skin.empty()) {
      level.skin.reserve(origin.size());
      for (const std::uint32_t o : origin) level.skin.push_back(params.skin[o]);
    }
    if (!params.colours.empty()) {
      level.colours.reserve(origin.size());
      for (const std::uint32_t o : origin) level.colours.push_back(params.colours[o]);
    }
    set.levels.push_back(std::move(level));
  }

  // Errors against LOD0.
  const TriMesh& lod0 = set.levels[0].mesh;
  set.lod0_diagonal_m = static_cast<double>(bounding_box(lod0).diagonal());
  const TriangleBvh lod0_bvh(lod0);
  for (std::size_t i = 1; i < set.levels.size(); ++i) {
    if (!set.levels[i].simplified) {  // a copy of the level before: the same error, exactly
      set.levels[i].error = set.levels[i - 1].error;
      continue;
    }
    const auto t0 = Clock::now();
    set.levels[i].error =
        measure_lod_error(set.levels[i].mesh, lod0, lod0_bvh, set.lod0_diagonal_m, params.error);
    set.levels[i].error_ms = ms_since(t0);
  }
  // The input's hierarchy, built once for the two that need it.
  const bool textured = !params.colours.empty() && params.max_texture_size > 0;
  const bool measured = params.measure_lod0_against_input && set.levels[0].simplified;
  std::optional<TriangleBvh> input_bvh;
  if (textured || measured) input_bvh.emplace(input);
  if (measured) {
    set.lod0_vs_input =
        measure_lod_error(lod0, input, *input_bvh, set.lod0_diagonal_m, params.error);
  }

  // The order a crowd engine relies on: fewer faces and more error at every step down.
  std::string problems;
  auto note = [&problems](const std::string& s) { problems += (problems.empty() ? "" : "; ") + s; };
  for (std::size_t i = 1; i < set.levels.size(); ++i) {
    const LodLevel& a = set.levels[i - 1];
    const LodLevel& b = set.levels[i];
    const std::string pair = "level " + std::to_string(i) + " (" + b.name + ")";
    if (b.mesh.faces.size() >= a.mesh.faces.size()) {
      set.faces_decrease = false;
      note(pair + " has " + std::to_string(b.mesh.faces.size()) + " faces, not fewer than the " +
           std::to_string(a.mesh.faces.size()) + " of level " + std::to_string(i - 1));
    }
    if (b.error.rms_m < a.error.rms_m || b.error.max_m < a.error.max_m) {
      set.errors_rise = false;
      note(pair + " has a smaller error than level " + std::to_string(i - 1) + " (rms " +
           std::to_string(b.error.rms_m) + " < " + std::to_string(a.error.rms_m) + " m or max " +
           std::to_string(b.error.max_m) + " < " + std::to_string(a.error.max_m) + " m)");
    }
  }
  set.order_problems = problems;
  note_switches(ladder, set);
  if (textured)
    bake_level_textures(input, *input_bvh, params.colours, params.max_texture_size, set);
  set.total_ms = ms_since(t_start);
  return set;
}

}  // namespace booth::core
