// SPDX-License-Identifier: Apache-2.0
#pragma once
// Reading and writing meshes: PLY (ASCII, binary of either byte order), OBJ and OFF, read by the
// booth's own validating parsers (mesh_io.cpp says why not OpenMesh's IO), so that a bad file is an
// error that names the file and the reason, never a crash or a silently wrong mesh.

#include <array>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "booth/config/errors.hpp"
#include "booth/core/mesh.hpp"

namespace booth::core {

// A mesh file could not be read or written. what() reads
// "<path>: <operation>: <reason>", for example
// "head.ply: read: face 12 references vertex 9001, but the file has 500 vertices".
// error_number() is the errno of a failed system call (ENOSPC for a full disk), else 0.
class MeshIoError : public booth::InputError {
 public:
  explicit MeshIoError(const std::string& what, int error_number = 0)
      : booth::InputError(what), error_number_(error_number) {}
  [[nodiscard]] int error_number() const { return error_number_; }

 private:
  int error_number_;
};

enum class MeshFormat { kPly, kObj, kOff };

// The format from the file name's extension (.ply, .obj, .off; case-insensitive).
// Throws MeshIoError naming the path and the extensions accepted otherwise.
MeshFormat format_from_path(const std::filesystem::path& path);

// Reads a triangle mesh: every face of the file, in file order, with the file's vertex numbering
// (vertex i of the file is positions[i]; vertices that no face uses are kept). Polygons are
// triangulated as fans (v0, vi, vi+1), in the file's orientation. Faces that make an edge or a
// vertex non-manifold, duplicate faces, and faces that repeat a vertex are kept as they are: they
// are not read errors but the cleaner's to repair (repair() drops a repeated vertex as degenerate).
// Text formats take one vertex or face per line. Throws MeshIoError for: a missing or unreadable
// file, an unknown extension, a truncated or garbage file (including data after the last element
// its header declares), a face with fewer than 3 vertices or one that references a vertex out of
// range, a NaN, infinite or beyond-float coordinate, or a file with no faces. Messages number
// vertices and faces from 0 in file order (text formats also give the line). O(file size).
TriMesh read_mesh(const std::filesystem::path& path);

// A per-vertex scalar property beside the positions, PLY only: skin weights (skin.hpp), colours.
struct VertexColumn {
  enum class Type { kUInt8, kUInt16, kFloat32 };
  std::string name;            // the PLY property's name, not x, y or z
  Type type = Type::kFloat32;  // as written; integer types take values rounded, in range
  std::vector<double> values;  // one per vertex
};

// read_mesh, plus the vertex properties named in `names` (scalar, any PLY type), one column each
// in that order. Throws MeshIoError as read_mesh does, and naming the path and the property for a
// file that is not PLY or whose vertex element lacks one of them.
// With `optional`, a file that is not PLY or lacks one of them is read as read_mesh reads it and
// `columns` comes back empty.
TriMesh read_mesh_columns(const std::filesystem::path& path, std::span<const std::string> names,
                          std::vector<std::vector<double>>& columns, bool optional = false);

// An OBJ's texture mapping, when every face gives its corners' texture coordinates (f v/vt ...):
// one (u, v) per corner of each triangle, in the order of the mesh's faces (polygons split into
// fans as the faces are), and the material library and the one material the faces use ("" when
// the file names none).
struct TextureMapping {
  std::vector<std::array<Vec2f, 3>> corner_uv;  // empty: some face has no texture coordinates
  std::string mtllib;
  std::string material;
};

// read_mesh, plus the texture mapping of an OBJ (a file of another format comes back with none).
// Throws MeshIoError as read_mesh does, also for a vt reference out of range, a vt line without
// two finite numbers, or faces that use more than one material.
TriMesh read_mesh_texture_mapping(const std::filesystem::path& path, TextureMapping& mapping);

// read_mesh, plus each group of vertex properties the file has whole: columns[g] holds group g's
// properties in order (one value per vertex each), or is empty when the file is not PLY or its
// vertex element lacks one of them. The file is read once. Throws MeshIoError as read_mesh does.
TriMesh read_mesh_column_groups(const std::filesystem::path& path,
                                std::span<const std::vector<std::string>> groups,
                                std::vector<std::vector<std::vector<double>>>& columns);

struct WriteOptions {
  bool binary = true;  // PLY only: binary little-endian (default) or ASCII; OBJ is always text
  // PLY only: written after x, y, z in this order; each one value per vertex, finite and within
  // its type's range (else MeshIoError); for any other format a MeshIoError.
  std::span<const VertexColumn> columns;
};

// Writes PLY or OBJ by the extension, atomically: to "<path>.tmp", fsynced, then renamed over path,
// so a reader never sees a half-written file. Throws MeshIoError naming the path and reason, also
// for a mesh read_mesh would reject (a face index out of range, a non-finite coordinate); an empty
// mesh is written as such.
void write_mesh(const std::filesystem::path& path, const TriMesh& mesh, WriteOptions options = {});

}  // namespace booth::core
