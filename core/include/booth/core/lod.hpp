// SPDX-License-Identifier: Apache-2.0
#pragma once
// A LOD set: the levels of detail of one avatar, built by the feature-preserving simplifier
// (simplify.hpp, the paper's 2.2) down a LOD ladder (config/lod_ladder.hpp), each level measured
// against the finest one (the paper's section 3: a fine, a medium and a rough model for a crowd).
//
// How the levels are made. LOD0 is the input simplified to the ladder's first target (or the
// input itself when the target is "full" or not below the input's face count). Every further level
// is simplified from the level before it, not from LOD0, because:
//  * with the paper's halfedge collapse a vertex that survives keeps its position, so each level's
//    vertices are a subset of the previous level's: the levels nest, and what a viewer sees vanish
//    when an engine switches down is exactly what the simplifier judged least important, once;
//  * each level then costs O(F_prev log F_prev), so the whole set costs little more than LOD0;
//  * the preserve weights follow the surviving vertices from the input through every level (found
//    by position, which halfedge collapse keeps bit for bit), so a mask's "vertices" regions keep
//    meaning the input's vertex numbers on every level.
// The price is that errors compound; they are measured against LOD0 on every level, so a level
// that got worse than it should shows in its error (tests/unit/test_lod.cpp bounds what the chain
// costs against simplifying from LOD0 directly; docs/findings.md, "Measured in the headers before",
// has the figure).
//
// The error of a level is the symmetric sampled surface distance to LOD0 (surface_distance.hpp):
// RMS and max, in metres and in percent of LOD0's bounding-box diagonal; LOD0's own is 0. The set
// checks that faces fall strictly and both errors rise (do not fall) from level to level and says
// so; it is not an error when they do not (a tiny input may have fewer faces than the medium
// target): the caller decides (booth lod exits with kExitTarget).
//
// Complexity: O(F log F) for LOD0 plus the chain; the error measure O((samples + V) log F) per
// level. Memory: the simplifier's working set for the largest step plus a copy of each level.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "booth/config/lod_ladder.hpp"
#include "booth/core/colour.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/simplify.hpp"
#include "booth/core/skin.hpp"
#include "booth/core/surface_distance.hpp"
#include "booth/core/texture_bake.hpp"

namespace booth::core {

struct LodParams {
  // Per input vertex: Algorithm 1's constant a >= 0, or kNotPreserved (masks.hpp); empty for none.
  // A level's `a` in the ladder replaces every a >= 0 on that level.
  std::span<const float> preserve;
  // Per input vertex, non-zero: never removed (simplify.hpp); empty for none.
  std::span<const std::uint8_t> locked;
  // Per input vertex, its skin (skin.hpp); empty for none. Every level's vertices keep their input
  // vertex's skin: the halfedge collapse moves no survivor, so nothing needs interpolating.
  std::span<const VertexSkin> skin;
  // Per input vertex, its colour (colour.hpp); empty for none. Every level's vertices keep their
  // input vertex's colour, as they keep its skin; the simplifier weighs them (colour_weight,
  // simplify.hpp) so that the colour edges of the face hold.
  std::span<const Rgb8> colours;
  double colour_weight = SimplifyParams{}.colour_weight;
  // With colours: each level gets a texture atlas and the input's colour baked into it
  // (texture_bake.hpp), max_texture_size texels a side at screen coverage 1 and, further down,
  // in proportion to its screen coverage (a power of two, at least kMinLevelTexture, at most
  // max_texture_size; larger when its charts need it). 0: no textures.
  int max_texture_size = 1024;
  double curvature_weight = SimplifyParams{}.curvature_weight;
  double max_normal_change_deg = SimplifyParams{}.max_normal_change_deg;
  std::uint64_t seed = SimplifyParams{}.seed;
  std::size_t memory_budget_bytes = 0;  // per simplify step; 0 for no limit
  SurfaceDistanceParams error;          // samples and seed of the error measure
  bool measure_lod0_against_input = true;
  // The level-switch check, used when the ladder sets switch_ssim: how alike `coarser` looks to
  // `finer` seen from `distance_m` (1: the same picture; the caller renders, e.g. with
  // ui::switch_ssim). A level below the ladder's switch_ssim is made again from the level before
  // with a quarter more faces at a time, at most kMaxSwitchRaises times and always with fewer
  // faces than the level before, until it holds; when none does, the most alike is kept and the
  // set says so (LodSet::switch_problems). Empty: no check.
  std::function<double(const TriMesh& finer, const TriMesh& coarser, double distance_m)>
      switch_similarity;
};

inline constexpr int kMaxSwitchRaises = 6;
inline constexpr int kMinLevelTexture = 256;

// Error in metres and as a share of a diagonal (in percent).
struct LodError {
  double rms_m = 0.0;
  double max_m = 0.0;
  double rms_percent = 0.0;  // of LOD0's bounding-box diagonal
  double max_percent = 0.0;
  std::size_t samples = 0;  // points measured, both directions
};

struct LodLevel {
  std::string name;
  std::optional<std::size_t> target_faces;  // the ladder's; nullopt: "full"
  double switch_distance_m = 0.0;           // from the ladder
  double screen_coverage = 1.0;             // config::screen_coverage at switch_distance_m
  std::optional<double> a;                  // the ladder's override, if any
  TriMesh mesh;
  SkinWeights skin;         // one per vertex of mesh when LodParams::skin was given
  VertexColours colours;    // one per vertex of mesh when LodParams::colours was given
  UvAtlas atlas;            // with colours and LodParams::max_texture_size > 0: the level's
  Texture texture;          // atlas and its baked texture; else empty
  double texture_ms = 0.0;  // atlas and bake
  bool simplified = false;  // false: a copy of the level before (or of the input)
  SimplifyReport simplify;  // the step that made it (zeros when not simplified)
  std::optional<double> switch_similarity;  // against the level before, when it was checked
  std::size_t raised_from_faces = 0;        // the ladder's target when the check raised it; 0: not
  std::size_t preserved_vertices = 0;       // this level's vertices with a >= 0
  LodError error;                           // against LOD0
  double build_ms = 0.0;                    // simplify step
  double error_ms = 0.0;                    // error measure
};

struct LodSet {
  std::vector<LodLevel> levels;
  std::size_t input_faces = 0;
  std::size_t input_vertices = 0;
  double lod0_diagonal_m = 0.0;
  std::optional<LodError> lod0_vs_input;  // when LOD0 was simplified and it was asked for
  bool faces_decrease = true;             // faces[i] < faces[i-1] for every level
  bool errors_rise = true;                // rms and max never fall from a level to the next
  std::string order_problems;   // what broke either, one "; "-separated phrase each; empty if none
  bool switches_hold = true;    // every checked level reached the ladder's switch_ssim
  std::string switch_problems;  // the levels that did not, "; "-separated; empty if none
  double total_ms = 0.0;
};

// Builds the set. The input must be a 2-manifold triangle mesh without duplicate or degenerate
// faces (what simplify() requires; core::repair makes one), in metres. Throws
// std::invalid_argument naming the reason for an empty ladder, an input without faces, a
// non-manifold input or preserve/locked/skin spans of the wrong size, a max_texture_size out of
// its range, and MemoryBudgetError
// (simplify.hpp) when a step's working set exceeds the budget.
[[nodiscard]] LodSet build_lod_set(const TriMesh& input, const config::LodLadder& ladder,
                                   const LodParams& params = {});

// The error of `mesh` against `reference`, whose hierarchy and diagonal are given.
[[nodiscard]] LodError measure_lod_error(const TriMesh& mesh, const TriMesh& reference,
                                         const TriangleBvh& reference_bvh, double diagonal,
                                         const SurfaceDistanceParams& params);

}  // namespace booth::core
