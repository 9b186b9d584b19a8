// SPDX-License-Identifier: Apache-2.0
#pragma once
// Binary glTF 2.0 (.glb) for crowd engines, written through Debian's tinygltf.
//
// What a file holds: per mesh, POSITION (float32 vec3, with the min/max glTF requires), NORMAL
// (float32 vec3, unit length: the area-weighted mean of the faces' normals at each vertex) and
// triangle indices (uint16 when the mesh has fewer than 65,535 vertices, else uint32), COLOR_0
// when the level has colours (uint8 RGBA, normalised, alpha opaque), one primitive of mode
// TRIANGLES, no material (engines use glTF's default material), all in one
// binary chunk with every view 4-byte aligned. Vertices no face uses are left out (glTF allows them
// but their normals would be undefined). Positions are written as they are: the booth's meshes are
// in metres with +Y up, which is glTF's convention, so no transform is added.
//
// A textured level (a UV atlas and its baked image, texture_bake.hpp) has instead of COLOR_0
// (which glTF multiplies with the texture) TEXCOORD_0 (float32 vec2), each vertex written once
// per chart it lies in (its copies share position, normal and skin, so no seam shades or bends),
// "_BOOTH_VERTEX" (float32 scalar, an application attribute: the mesh vertex each copy is, so
// that decode_glb gives back the mesh; glTF allows no uint32 vertex attribute, so a textured
// level has fewer than 2^24 vertices), and a material: baseColorTexture the JPEG image in the
// binary chunk, linear filtering with mipmaps, clamped to the edge, metallic 0, roughness 0.9.
//
// A LOD chain (MSFT_lod, Microsoft's vendor extension, listed in extensionsUsed and not in
// extensionsRequired, so a loader without it shows the finest level): node 0 holds LOD0 and is
// the scene's only node; its extension lists the nodes of LOD1..LODn in order, and its extras hold
// "MSFT_screencoverage": one value per level, the screen coverage down to which that level is
// shown (level i from the previous value down to value i; the last value 0 means the coarsest
// level is never culled).

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "booth/core/animation.hpp"
#include "booth/core/colour.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/skin.hpp"
#include "booth/core/texture_bake.hpp"

namespace booth::core {

struct GltfLevel {
  std::string name;                   // the node's and mesh's name
  const TriMesh* mesh = nullptr;      // not owned; must outlive the call
  const SkinWeights* skin = nullptr;  // with a GltfRig: one per vertex of mesh; not owned
  // When given, one per vertex of mesh (else std::invalid_argument): COLOR_0, unsigned bytes
  // normalised, RGBA with alpha 255. Not owned.
  const VertexColours* colours = nullptr;
  // A texture (both or neither, else std::invalid_argument): the level's atlas (one corner UV per
  // face of mesh) and its image as JPEG bytes. Not owned. It takes the place of colours.
  const UvAtlas* atlas = nullptr;
  const std::vector<std::uint8_t>* base_colour_jpeg = nullptr;
};

// A skinned file (issue 16): the skeleton as a tree of joint nodes named as its joints (each at
// its bind position relative to its parent, no rotation), one skin that every level's node uses
// (its inverse bind matrices undo the bind positions), JOINTS_0 (unsigned byte up to 256 joints,
// else unsigned short) and WEIGHTS_0 (float) on every vertex, and each clip as an animation of
// the joint nodes' rotations (and the translated joint's translation), LINEAR, times in seconds.
// The joint roots are scene nodes beside node 0.
struct GltfRig {
  const Skeleton* skeleton = nullptr;         // not owned
  std::span<const AnimationClip> animations;  // made for that skeleton
};

// One mesh as a .glb file's bytes. Throws std::invalid_argument for a mesh without faces, a face
// referencing a vertex out of range or a non-finite position, and with a rig for a level without
// one skin a vertex or a joint index beyond the skeleton.
[[nodiscard]] std::string encode_glb(const TriMesh& mesh, const std::string& name);
[[nodiscard]] std::string encode_glb(const GltfLevel& level, const GltfRig* rig);

// Levels finest first, chained with MSFT_lod, with MSFT_screencoverage hints: `screen_coverage`
// has one value per level, strictly decreasing, each in [0, 1]. Throws std::invalid_argument as
// encode_glb does, and for an empty level list or a wrong coverage list.
[[nodiscard]] std::string encode_glb_lod_chain(std::span<const GltfLevel> levels,
                                               std::span<const double> screen_coverage,
                                               const GltfRig* rig = nullptr);

// Reads back mesh `mesh_index` of .glb bytes (a level file holds one mesh; in lods.glb mesh i is
// level i): its first TRIANGLES primitive's POSITION and indices (uint8/16/32), for viewers and
// contact sheets (a textured level's copies of a vertex, by _BOOTH_VERTEX, are one vertex
// again). Not a general glTF importer: no node transforms, no other primitives. Throws
// MeshIoError "glTF: <reason>" for bytes that are not a valid .glb, a missing mesh, or an accessor
// that is out of its buffer or of the wrong type.
[[nodiscard]] TriMesh decode_glb(std::string_view bytes, std::size_t mesh_index = 0);

// The skin of mesh `mesh_index` of .glb bytes, as encode_glb writes it: the skeleton of the file's
// first skin (joint names from their nodes, parents from the node tree, bind positions from the
// inverse bind matrices) and JOINTS_0 / WEIGHTS_0 of that mesh's first triangle primitive, one
// per vertex of decode_glb's mesh. nullopt for a file without a skin. Throws MeshIoError as
// decode_glb does, and for a skin whose accessors do not fit the mesh.
struct GlbSkin {
  Skeleton skeleton;
  SkinWeights skin;
};
[[nodiscard]] std::optional<GlbSkin> decode_glb_skin(std::string_view bytes,
                                                     std::size_t mesh_index = 0);

// The vertex colours of mesh `mesh_index` of .glb bytes: its first triangle primitive's COLOR_0
// (VEC3 or VEC4; float, or normalised unsigned byte or short; alpha dropped), one per vertex of
// decode_glb's mesh, rounded to 8 bits; without COLOR_0, its material's JPEG baseColorTexture
// sampled at each vertex's TEXCOORD_0 (the mean over a vertex's copies); empty for a mesh with
// neither. Throws MeshIoError as decode_glb does, and for a COLOR_0, texture coordinates or an
// image that do not fit the mesh.
[[nodiscard]] VertexColours decode_glb_colours(std::string_view bytes, std::size_t mesh_index = 0);

// The per-vertex unit normals that the files carry (see above), one per position; a vertex no
// face uses gets +Y, and one whose faces' normals cancel exactly gets its largest face's.
[[nodiscard]] std::vector<Vec3f> vertex_normals(const TriMesh& mesh);

}  // namespace booth::core
