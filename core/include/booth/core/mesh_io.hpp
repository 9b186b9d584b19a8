#pragma once
// Reading and writing meshes. Readers go through OpenMesh's IO (PLY ASCII and binary, OBJ, OFF),
// then every result is validated here, so that a bad file is an error that names the file and the
// reason, never a crash or a silently wrong mesh.

#include <filesystem>
#include <stdexcept>
#include <string>

#include "booth/core/mesh.hpp"

namespace booth::core {

// A mesh file could not be read or written. what() reads
// "<path>: <operation>: <reason>", for example
// "head.ply: read: face 12 references vertex 9001, but the file has 500 vertices".
class MeshIoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class MeshFormat { kPly, kObj, kOff };

// The format from the file name's extension (.ply, .obj, .off; case-insensitive).
// Throws MeshIoError naming the path and the extensions accepted otherwise.
MeshFormat format_from_path(const std::filesystem::path& path);

// Reads a triangle mesh. Polygons are triangulated (fan), in the file's orientation. Throws
// MeshIoError for: a missing or unreadable file, an unknown extension, a truncated or garbage file,
// a face that references a vertex out of range or repeats a vertex, a NaN or infinite
// coordinate, or a file with no faces. Vertices that no face uses are kept (index-stable).
TriMesh read_mesh(const std::filesystem::path& path);

struct WriteOptions {
  bool binary = true;  // PLY only: binary little-endian (default) or ASCII; OBJ is always text
};

// Writes PLY or OBJ by the extension, atomically: to "<path>.tmp", then renamed over path, so a
// reader never sees a half-written file. Throws MeshIoError naming the path and reason.
void write_mesh(const std::filesystem::path& path, const TriMesh& mesh, WriteOptions options = {});

}  // namespace booth::core
