// SPDX-License-Identifier: Apache-2.0
// libFuzzer target for the mesh readers (core/mesh_io.hpp), one program per format: the build
// defines BOOTH_FUZZ_MESH_EXT (".ply", ".obj" or ".off") and the input is written to a file of
// that extension and read with core::read_mesh. Any input must either read into a mesh that keeps
// read_mesh's contract (faces, every index in range, finite coordinates; check_topology runs on
// it; written as binary PLY it reads back the same) or throw MeshIoError naming the file; anything
// else (a crash, another exception, a contract broken on success) is a finding. The texture
// mapping reader (read_mesh_texture_mapping: OBJ's vt, mtllib, usemtl) reads the same input: the
// same mesh and one mapping a face, or none, or MeshIoError naming the file.

#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <string_view>

#include "booth/core/mesh_io.hpp"
#include "booth/core/topology.hpp"

#ifndef BOOTH_FUZZ_MESH_EXT
#error "BOOTH_FUZZ_MESH_EXT must be the extension, e.g. \".ply\""
#endif

namespace {

using booth::core::TriMesh;

void check_contract(const TriMesh& mesh, const std::string& back_path) {
  if (mesh.faces.empty()) std::abort();
  for (const auto& p : mesh.positions) {
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) std::abort();
  }
  for (const auto& f : mesh.faces) {
    for (std::uint32_t v : f) {
      if (v >= mesh.positions.size()) std::abort();
    }
  }
  const auto topology = booth::core::check_topology(mesh);
  if (topology.faces != mesh.faces.size()) std::abort();
  booth::core::write_mesh(back_path, mesh);
  const TriMesh back = booth::core::read_mesh(back_path);
  if (back.faces != mesh.faces || back.positions != mesh.positions) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string stem = "/dev/shm/fuzz-mesh-" + std::to_string(::getpid());
  static const std::string path = stem + BOOTH_FUZZ_MESH_EXT;
  static const std::string back_path = stem + "-back.ply";
  // Removed at exit (a static's destructor), so that runs leave nothing in /dev/shm.
  static const struct Cleanup {
    ~Cleanup() {
      std::remove(path.c_str());
      std::remove(back_path.c_str());
    }
  } cleanup;
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    check_contract(booth::core::read_mesh(path), back_path);
  } catch (const booth::core::MeshIoError& e) {
    // "<path>: read: <reason>" (or the write-back's path, which would itself be a finding).
    if (std::string_view(e.what()).substr(0, path.size()) != path) std::abort();
  }
  try {
    booth::core::TextureMapping mapping;
    const TriMesh mesh = booth::core::read_mesh_texture_mapping(path, mapping);
    if (!mapping.corner_uv.empty() && mapping.corner_uv.size() != mesh.faces.size()) std::abort();
    for (const auto& corners : mapping.corner_uv) {
      for (const auto& uv : corners) {
        if (!std::isfinite(uv.x()) || !std::isfinite(uv.y())) std::abort();
      }
    }
  } catch (const booth::core::MeshIoError& e) {
    if (std::string_view(e.what()).substr(0, path.size()) != path) std::abort();
  }
  return 0;
}
