// SPDX-License-Identifier: Apache-2.0
#pragma once
// A rigged body from MakeHuman's CC0 assets (tests/data/makehuman/README.md says what each file
// is): the base mesh morphed by targets, its skeleton placed on the morphed joint cubes, and its
// skin weights, cut down to the body's own vertices. `booth template` makes body templates from it.
//
// MakeHuman's macro model: a body of gender g (0 female .. 1 male) and ethnic mix (e_african,
// e_asian, e_caucasian; >= 0, summing to 1) at age "young" is
//   base + sum over ethnic e of  e * (g * T(e, male) + (1 - g) * T(e, female)),
// T(e, s) the target "<e>-<s>-young.target". Further targets (a technician's own) add on top, each
// with its weight. Targets move the joint cubes too, so the skeleton follows the morphed body.

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "booth/config/errors.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/skin.hpp"

namespace booth::core {

// Bad MakeHuman input: what() names the file and the reason, for example
// "extra.target: line 12: vertex 20001, but the base mesh has 19158: a target of another mesh".
class MakeHumanError : public booth::DataError {
 public:
  using booth::DataError::DataError;
};

struct MakeHumanFiles {
  std::filesystem::path base_mesh;  // base.obj: the whole mesh, helpers and joint cubes
  std::filesystem::path groups;     // basemesh_vertex_groups.json: each group's index ranges
  std::filesystem::path rig;        // rig.<name>.json: bones, their parents, head positions
  std::filesystem::path weights;    // weights.<name>.json: {bone: [[vertex, weight], ...]}
};

struct WeightedTarget {
  std::filesystem::path file;
  double weight = 1.0;
};

struct MacroBody {
  double gender = 0.5;                                      // 0 female .. 1 male
  std::array<double, 3> ethnic{1.0 / 3, 1.0 / 3, 1.0 / 3};  // african, asian, caucasian
  std::filesystem::path targets_dir;  // holds the six "<ethnic>-<sex>-young.target" files
};

// The macro model's targets with their weights (only those of weight > 0). Throws
// MakeHumanError for a gender outside [0, 1] or an ethnic mix with a negative share or not summing
// to 1 (within 1e-6).
[[nodiscard]] std::vector<WeightedTarget> macro_targets(const MacroBody& body);

struct RiggedBody {
  TriMesh mesh;          // the group "body" alone, in the base mesh's units (dm) and axes
  SkinWeights skin;      // one per vertex of mesh
  Skeleton skeleton;     // every bone's head, at the morphed joint cube's centre (or vertex mean)
  std::string rig_name;  // the rig file's stem: "rig.game_engine"
};

// Reads the files, applies the targets (in order) to the whole base mesh, places the joints,
// keeps the body group's faces and their vertices with the four strongest weights of each,
// renormalised. Throws MeshIoError for a base mesh that cannot be read, and MakeHumanError naming
// the file for: a JSON file that is not what it should be, a group or cube named by the rig that
// the groups lack, a bone of the weights that the rig lacks, a parent missing or a cycle, a target
// line that is not "index dx dy dz" or names a vertex beyond the base mesh (a target of another
// mesh), and weights that do not cover the body (a body vertex with none).
[[nodiscard]] RiggedBody load_makehuman_body(const MakeHumanFiles& files,
                                             const std::vector<WeightedTarget>& targets);

}  // namespace booth::core
