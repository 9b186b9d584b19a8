// SPDX-License-Identifier: Apache-2.0
#pragma once
// What a mesh file's vertices carry beside their positions, kept by the tools that change a mesh
// (booth clean, booth simplify): a skin (skin.hpp) and colours (colour.hpp), each when the file
// has it whole. The changed mesh takes them from the closest point of the one it was made from:
// the vertices it kept exactly, the ones it moved or made interpolated.

#include <filesystem>

#include "booth/core/colour.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/skin.hpp"

namespace booth::core {

struct AttributedMesh {
  TriMesh mesh;
  SkinWeights skin;       // empty: the file has none
  VertexColours colours;  // empty: the file has none
};

// The mesh of `path` with its skin and its colours when it is a PLY that has them (the file read
// once). Throws MeshIoError as read_mesh does, SkinError as read_skinned_mesh does.
[[nodiscard]] AttributedMesh read_attributed_mesh(const std::filesystem::path& path);

struct KeptAttributes {
  bool skin = false;
  bool colours = false;
};

// Writes `mesh`, a changed copy of `source.mesh`, with what source carries transferred onto it
// (transfer_skin, transfer_colours) when `path` is a PLY, else the mesh alone; binary unless
// `binary` is false. Returns what was written beside the positions. Throws MeshIoError as
// write_mesh does.
KeptAttributes write_mesh_keeping_attributes(const std::filesystem::path& path, const TriMesh& mesh,
                                             const AttributedMesh& source, bool binary = true);

// Writes `mesh.mesh` with the skin and the colours it carries (each when not empty) as PLY
// vertex properties; a path that is not .ply gets the mesh alone. Throws std::invalid_argument
// when a non-empty skin or colours is not one per vertex, MeshIoError as write_mesh does.
void write_attributed_mesh(const std::filesystem::path& path, const AttributedMesh& mesh,
                           bool binary = true);

}  // namespace booth::core
