// SPDX-License-Identifier: Apache-2.0
#pragma once
// Skeletons and skin weights: what turns an avatar into one an engine can animate (issue 16).
//
// A Skeleton is a tree of joints in their bind pose: joint i's parent comes before it (roots have
// parent -1), so a walk in index order meets every parent before its children, as glTF's skin
// and any forward-kinematics pass want. Positions are in the frame of the mesh they rig.
//
// Skin weights are, per vertex, four (joint, weight) influences with weights >= 0 summing to 1,
// strongest first (glTF's JOINTS_0 / WEIGHTS_0 hold exactly four). A rig with more influences a
// vertex (MakeHuman's has up to 7) keeps its four largest, renormalised: strongest_influences.
//
// Weights follow a mesh through every step that changes it by transfer_skin: each vertex of the
// new mesh takes the skin of the closest point of the old surface, interpolated over that
// triangle. A vertex that sits on an old vertex (what the halfedge collapse and the cleaner keep)
// gets that vertex's skin exactly; a new vertex (a cut's, a fusion's, a moved placement's) gets the
// blend of the triangle it lies on, so weights stay as smooth as the source's across it.
//
// On disk a mesh carries its skin as PLY vertex properties beside x, y, z: joint0..joint3 (ushort)
// and weight0..weight3 (float), read and written by read_skinned_mesh / write_skinned_mesh.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "booth/config/errors.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/mesh_io.hpp"

namespace booth::core {

inline constexpr std::size_t kSkinInfluences = 4;
// Joint indices are stored as 16 bits (glTF's UNSIGNED_SHORT JOINTS_0).
inline constexpr std::size_t kMaxJoints = 65535;

struct Joint {
  std::string name;
  int parent = -1;                 // index of the parent joint, < this joint's index; -1 for a root
  Vec3d position = Vec3d::Zero();  // bind pose, in the rigged mesh's frame
};

struct Skeleton {
  std::vector<Joint> joints;

  [[nodiscard]] std::size_t size() const { return joints.size(); }
  [[nodiscard]] bool empty() const { return joints.empty(); }
  // The index of the joint of that name, or nullopt.
  [[nodiscard]] std::optional<std::size_t> find(std::string_view name) const;
  // Joint j's bind position relative to its parent's (to the origin for a root): the translation
  // of its node in a glTF file, and of its local transform when posed. Precondition: j < size().
  [[nodiscard]] Vec3d local_offset(std::size_t j) const;
};

struct VertexSkin {
  std::array<std::uint16_t, kSkinInfluences> joints{};
  std::array<float, kSkinInfluences> weights{};  // >= 0, sum 1, non-increasing; unused slots 0
  friend bool operator==(const VertexSkin&, const VertexSkin&) = default;
};
using SkinWeights = std::vector<VertexSkin>;

// Bad skin data: what() names the file or mesh and the reason, for example
// "female.ply: vertex 17: weights sum to 0.62, not 1".
class SkinError : public booth::DataError {
 public:
  using booth::DataError::DataError;
};

// Checks a skeleton: at least one joint, names not empty and unique, each parent before its child
// (so there are no cycles), positions finite. Throws SkinError "<source>: <reason>".
void check_skeleton(const Skeleton& skeleton, std::string_view source);

// The four largest of any number of (joint, weight) influences (weights > 0 count; a joint named
// twice has its weights added), renormalised to sum 1, strongest first, ties by joint index.
// Throws SkinError when no influence has a positive weight.
[[nodiscard]] VertexSkin strongest_influences(
    std::vector<std::pair<std::uint16_t, double>> influences);

// Checks that a skin covers a mesh of `vertex_count` vertices rigged by `joint_count` joints: one
// entry per vertex, every joint index in range, weights finite, >= 0, summing to 1 within 1e-4.
// Throws SkinError "<source>: vertex <i>: <reason>" for the first that is not.
void check_skin(const SkinWeights& skin, std::size_t vertex_count, std::size_t joint_count,
                std::string_view source);

// The skin of every vertex of `target` from the surface of `source` (see the top of this file).
// Preconditions: source has faces and source_skin has one entry per source vertex. O((V_t) log F_s)
// after an O(F_s log F_s) hierarchy.
[[nodiscard]] SkinWeights transfer_skin(const TriMesh& source, const SkinWeights& source_skin,
                                        const TriMesh& target);

// Smooths the skin over the mesh's edges: `iterations` Jacobi steps in which every vertex not
// `fixed` takes the mean of its neighbours' weights (joint by joint), then its four strongest.
// Fixed vertices keep theirs and pull their neighbours toward them. This takes the jumps out of a
// transferred skin where neighbouring vertices found their closest points far apart (under a
// scanned chin: one on the template's chin, the next on its neck), which would stretch or crease
// the surface between them when the joints move. Preconditions: one skin and one flag (or none:
// nothing fixed) per vertex, every joint index below joint_count. O(iterations (E + V J)).
void smooth_skin(const TriMesh& mesh, SkinWeights& skin, std::span<const std::uint8_t> fixed,
                 std::size_t joint_count, int iterations);

// The joints' positions and every vertex weight unchanged, the positions moved by `transform`
// (for example into the booth's frame with the mesh it rigs).
void transform_skeleton(Skeleton& skeleton, const Eigen::Affine3d& transform);

// The joint most of a vertex's weight belongs to: its first influence.
[[nodiscard]] inline std::uint16_t dominant_joint(const VertexSkin& s) {
  return s.joints[0];
}

// A mesh and its skin, read from a PLY with the vertex properties above. Throws MeshIoError for a
// file read_mesh refuses or one without those properties (naming the first one missing), and
// SkinError for weights check_skin refuses (with joint_count = kMaxJoints: the caller checks them
// against its skeleton).
struct SkinnedMesh {
  TriMesh mesh;
  SkinWeights skin;
};
[[nodiscard]] SkinnedMesh read_skinned_mesh(const std::filesystem::path& path);

// Writes mesh and skin as a PLY (atomically, as write_mesh; binary unless `binary` is false).
// Precondition: one skin entry a vertex. Throws MeshIoError naming the path and the reason.
void write_skinned_mesh(const std::filesystem::path& path, const TriMesh& mesh,
                        const SkinWeights& skin, bool binary = true);

// The skin's PLY vertex properties (joint0..3 as ushort, weight0..3 as float), their names in
// that order, and the columns read back as a checked skin (SkinError naming `source` and the
// vertex for a joint that is not an index or weights check_skin refuses, with joint_count =
// kMaxJoints). Precondition of skin_from_columns: the 8 columns, `vertices` values each.
[[nodiscard]] std::vector<std::string> skin_property_names();
[[nodiscard]] std::vector<VertexColumn> skin_columns(const SkinWeights& skin);
[[nodiscard]] SkinWeights skin_from_columns(std::span<const std::vector<double>> columns,
                                            std::size_t vertices, const std::string& source);

}  // namespace booth::core
