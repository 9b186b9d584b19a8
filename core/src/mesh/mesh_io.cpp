// SPDX-License-Identifier: Apache-2.0
// Why the booth parses mesh files itself instead of reading them through OpenMesh's IO.
//
// An experiment with Debian 12's OpenMesh 9.0 (IO::read_mesh into PolyMesh_ArrayKernelT and into
// TriMesh_ArrayKernelT, OFF and OBJ input) showed that it returns true for files it has changed:
//  * a face that would make an edge non-manifold (a third face on an edge), or that runs the same
//    way as its neighbour over a shared edge, is a "complex edge" to add_face and is re-added on
//    fresh copies of its vertices: a 5-vertex file with three faces on one edge comes back with 8
//    vertices, the defect gone and vertex i of the file no longer positions[i];
//  * a face that repeats a vertex or references one out of range is dropped, and a truncated file
//    or a NaN vertex line ends in a mesh with fewer faces;
// each with only a line in OpenMesh's log. Validating the raw file first and then reading it again
// with OpenMesh would parse every file twice and still need a reader of our own for exactly the
// files the cleaner exists to repair. So the small validating parsers below are the readers: they
// keep every face in file order with the file's vertex numbering, and everything they cannot
// represent is a MeshIoError. OpenMesh stays in the tests, as a cross-check on well-formed files.
//
// The text readers are line-based (one vertex or face per line, as writers emit them) and reject
// data after the last element the header declares: a header that disagrees with its body is
// reported where it happens, instead of shifting every later value into the wrong place.
//
// Writing is by hand too: the two layouts written are fixed, one buffered write of the 5 MB head
// takes milliseconds, and going through an OpenMesh mesh would run add_face again and split the
// non-manifold input that the cleaner has not repaired yet.
//
// The formats live in core/src/mesh/mesh_io/ (ply.cpp, obj.cpp, off.cpp, with what they share in
// formats.hpp); this file is the one dispatch: reading the file, the format from the extension,
// the checks every written mesh passes.

#include "booth/core/mesh_io.hpp"

#include "booth/storage/file_io.hpp"
#include "booth/storage/unique_fd.hpp"
#include "mesh_io/formats.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iomanip>
#include <limits>
#include <new>
#include <optional>
#include <sstream>
#include <string_view>
#include <utility>
#include <vector>

namespace booth::core {
namespace {

namespace fs = std::filesystem;
using mesh_format::cat;
using mesh_format::fail;
using mesh_format::Failure;
using mesh_format::kAxis;
using mesh_format::obj_text;
using mesh_format::ply_ascii;
using mesh_format::ply_binary;
using mesh_format::ply_vertex_scalars;
using mesh_format::read_obj;
using mesh_format::read_off;
using mesh_format::read_ply;

// ---------------------------------------------------------------------------------------------
// Files and descriptors

using storage::UniqueFd;

std::string read_file(const fs::path& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (st.type() == fs::file_type::not_found) {
    fail("no such file");
  }
  if (ec) {
    fail("cannot stat: ", ec.message());
  }
  if (fs::is_directory(st)) {
    fail("is a directory, not a mesh file");
  }
  if (!fs::is_regular_file(st)) {
    fail("not a regular file");
  }
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (!fd.valid()) {
    fail("cannot open: ", std::strerror(errno));
  }
  struct stat info {};
  if (::fstat(fd.get(), &info) != 0) {
    fail("cannot stat: ", std::strerror(errno));
  }
  std::string bytes(static_cast<std::size_t>(info.st_size), '\0');
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::read(fd.get(), bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n < 0) {
      fail("cannot read: ", std::strerror(errno));
    }
    if (n == 0) {
      break;  // the file shrank while we read it: parse what is there
    }
    done += static_cast<std::size_t>(n);
  }
  bytes.resize(done);
  return bytes;
}

// ---------------------------------------------------------------------------------------------
// Writers

void check_writable(const TriMesh& mesh) {
  if (mesh.positions.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
    fail(mesh.positions.size(), " vertices do not fit PLY's int indices");
  }
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(mesh.positions[v][k])) {
        fail("vertex ", v, " has a non-finite coordinate (", kAxis[static_cast<std::size_t>(k)],
             " = ", mesh.positions[v][k], "), which read_mesh would reject");
      }
    }
  }
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (const std::uint32_t v : mesh.faces[f]) {
      if (v >= mesh.positions.size()) {
        fail("face ", f, " references vertex ", v, ", but the mesh has ", mesh.positions.size(),
             " vertices");
      }
    }
  }
}

// Columns PLY can hold: one value per vertex, finite, within the type's range; named, not x/y/z,
// no name twice.
void check_columns(const TriMesh& mesh, std::span<const VertexColumn> columns) {
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const VertexColumn& col = columns[c];
    if (col.name.empty() || col.name == "x" || col.name == "y" || col.name == "z" ||
        col.name.find_first_of(" \t\n") != std::string::npos) {
      fail("a vertex column may not be named '", col.name, "'");
    }
    for (std::size_t d = 0; d < c; ++d) {
      if (columns[d].name == col.name) {
        fail("the vertex column '", col.name, "' is given twice");
      }
    }
    if (col.values.size() != mesh.positions.size()) {
      fail("the vertex column '", col.name, "' has ", col.values.size(), " values for ",
           mesh.positions.size(), " vertices");
    }
    const double top = col.type == VertexColumn::Type::kUInt8    ? 255.0
                       : col.type == VertexColumn::Type::kUInt16 ? 65535.0
                                                                 : 0x1.fffffep127;
    const double bottom = col.type == VertexColumn::Type::kFloat32 ? -top : 0.0;
    for (std::size_t v = 0; v < col.values.size(); ++v) {
      if (!std::isfinite(col.values[v]) || col.values[v] < bottom || col.values[v] > top) {
        fail("vertex ", v, ": ", col.name, " = ", col.values[v], " does not fit its type");
      }
    }
  }
}

std::optional<MeshFormat> format_of(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".ply") {
    return MeshFormat::kPly;
  }
  if (ext == ".obj") {
    return MeshFormat::kObj;
  }
  if (ext == ".off") {
    return MeshFormat::kOff;
  }
  return std::nullopt;
}

std::string unknown_extension(const fs::path& path) {
  const std::string ext = path.extension().string();
  return ext.empty() ? std::string("no file extension (accepted: .ply, .obj, .off)")
                     : cat("unknown extension '", ext, "' (accepted: .ply, .obj, .off)");
}

}  // namespace

MeshFormat format_from_path(const std::filesystem::path& path) {
  const auto format = format_of(path);
  if (!format) {
    throw MeshIoError(cat(path.string(), ": format: ", unknown_extension(path)));
  }
  return *format;
}

namespace {

// Runs a reader of `path`, turning its failures into MeshIoError "<path>: read: <reason>".
template <class Read>
TriMesh reading(const std::filesystem::path& path, const Read& read) {
  try {
    return read();
  } catch (const Failure& e) {
    throw MeshIoError(cat(path.string(), ": read: ", e.what()));
  } catch (const std::bad_alloc&) {
    throw MeshIoError(cat(path.string(), ": read: out of memory"));
  } catch (const std::length_error&) {
    throw MeshIoError(cat(path.string(), ": read: out of memory"));
  }
}

}  // namespace

TriMesh read_mesh(const std::filesystem::path& path) {
  return reading(path, [&path]() -> TriMesh {
    const auto format = format_of(path);
    if (!format) {
      fail(unknown_extension(path));
    }
    const std::string bytes = read_file(path);
    if (bytes.empty()) {
      fail("empty file");
    }
    switch (*format) {
      case MeshFormat::kPly:
        return read_ply(bytes);
      case MeshFormat::kObj:
        return read_obj(bytes);
      case MeshFormat::kOff:
        return read_off(bytes);
    }
    fail("unreachable format");
  });
}

TriMesh read_mesh_texture_mapping(const std::filesystem::path& path, TextureMapping& mapping) {
  mapping = TextureMapping{};
  if (format_of(path) != MeshFormat::kObj) return read_mesh(path);
  return reading(path, [&]() -> TriMesh {
    const std::string bytes = read_file(path);
    if (bytes.empty()) {
      fail("empty file");
    }
    return read_obj(bytes, &mapping);
  });
}

TriMesh read_mesh_columns(const std::filesystem::path& path, std::span<const std::string> names,
                          std::vector<std::vector<double>>& columns, bool optional) {
  if (optional && format_of(path) != MeshFormat::kPly) {
    columns.clear();
    return read_mesh(path);
  }
  return reading(path, [&]() -> TriMesh {
    if (format_of(path) != MeshFormat::kPly) {
      fail("vertex properties beside the positions are read from PLY only");
    }
    const std::string bytes = read_file(path);
    if (bytes.empty()) {
      fail("empty file");
    }
    return read_ply(bytes, names, &columns, optional);
  });
}

TriMesh read_mesh_column_groups(const std::filesystem::path& path,
                                std::span<const std::vector<std::string>> groups,
                                std::vector<std::vector<std::vector<double>>>& columns) {
  columns.assign(groups.size(), {});
  if (format_of(path) != MeshFormat::kPly) return read_mesh(path);
  return reading(path, [&]() -> TriMesh {
    const std::string bytes = read_file(path);
    if (bytes.empty()) {
      fail("empty file");
    }
    // The groups the vertex element has whole, read in one pass, then dealt back to them.
    const std::vector<std::string> present = ply_vertex_scalars(bytes);
    const auto has = [&present](const std::string& n) {
      return std::find(present.begin(), present.end(), n) != present.end();
    };
    std::vector<std::string> wanted;
    std::vector<std::size_t> whole;
    for (std::size_t g = 0; g < groups.size(); ++g) {
      if (groups[g].empty() || !std::all_of(groups[g].begin(), groups[g].end(), has)) continue;
      whole.push_back(g);
      wanted.insert(wanted.end(), groups[g].begin(), groups[g].end());
    }
    std::vector<std::vector<double>> flat;
    TriMesh mesh = read_ply(bytes, wanted, &flat);
    std::size_t next = 0;
    for (const std::size_t g : whole) {
      for (std::size_t k = 0; k < groups[g].size(); ++k)
        columns[g].push_back(std::move(flat[next++]));
    }
    return mesh;
  });
}

void write_mesh(const std::filesystem::path& path, const TriMesh& mesh, WriteOptions options) {
  try {
    const auto format = format_of(path);
    if (!format) {
      fail(unknown_extension(path));
    }
    if (*format == MeshFormat::kOff) {
      fail("writing OFF is not supported (write .ply or .obj)");
    }
    if (*format != MeshFormat::kPly && !options.columns.empty()) {
      fail("vertex properties beside the positions are written to PLY only");
    }
    check_writable(mesh);
    check_columns(mesh, options.columns);
    const std::string bytes = *format == MeshFormat::kObj ? obj_text(mesh)
                              : options.binary            ? ply_binary(mesh, options.columns)
                                                          : ply_ascii(mesh, options.columns);
    storage::write_file_atomically(path, bytes);
  } catch (const storage::FileError& e) {
    throw MeshIoError(e.what(), e.error_number());  // already "<path>: write: <reason>"
  } catch (const Failure& e) {
    throw MeshIoError(cat(path.string(), ": write: ", e.what()));
  } catch (const std::bad_alloc&) {
    throw MeshIoError(cat(path.string(), ": write: out of memory"));
  }
}

}  // namespace booth::core
