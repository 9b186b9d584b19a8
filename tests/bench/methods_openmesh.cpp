// SPDX-License-Identifier: Apache-2.0
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

#include <cstdio>
#include <optional>
#include <vector>

#include "methods.hpp"

namespace booth::bench {
namespace {

using Mesh = OpenMesh::TriMesh_ArrayKernelT<>;
using Decimater = OpenMesh::Decimater::DecimaterT<Mesh>;
using ModQuadric = OpenMesh::Decimater::ModQuadricT<Mesh>;

class OpenMeshRun final : public PreparedRun {
 public:
  OpenMeshRun(const core::TriMesh& input, std::size_t target_faces) : target_faces_(target_faces) {
    mesh_.reserve(input.positions.size(), 3 * input.faces.size() / 2, input.faces.size());
    std::vector<Mesh::VertexHandle> handles;
    handles.reserve(input.positions.size());
    for (const core::Vec3f& p : input.positions) {
      handles.push_back(mesh_.add_vertex(Mesh::Point(p.x(), p.y(), p.z())));
    }
    for (const core::Face& t : input.faces) {
      if (!mesh_.add_face(handles[t[0]], handles[t[1]], handles[t[2]]).is_valid()) ++rejected_;
    }
    // The decimater requests the status flags and releases them when it is destroyed; the flags
    // are reference-counted, so holding them here keeps the "deleted" marks alive until
    // garbage_collection() in result() (without this, garbage collection removes nothing).
    mesh_.request_vertex_status();
    mesh_.request_edge_status();
    mesh_.request_halfedge_status();
    mesh_.request_face_status();
  }

  void run() override {
    // Setting up the decimater (status flags, per-vertex quadrics in initialize()) is part of the
    // library's simplification, so it is inside the timed call.
    Decimater decimater(mesh_);
    ModQuadric::Handle quadric;
    decimater.add(quadric);
    decimater.initialize();
    decimater.decimate_to_faces(0, target_faces_);
  }

  core::TriMesh result() override {
    mesh_.garbage_collection();
    core::TriMesh out;
    out.positions.reserve(mesh_.n_vertices());
    for (const Mesh::VertexHandle v : mesh_.vertices()) {
      const Mesh::Point& p = mesh_.point(v);
      out.positions.emplace_back(p[0], p[1], p[2]);
    }
    out.faces.reserve(mesh_.n_faces());
    for (const Mesh::FaceHandle f : mesh_.faces()) {
      core::Face face{};
      std::size_t i = 0;
      for (const Mesh::VertexHandle v : mesh_.fv_range(f)) {
        face[i++] = static_cast<std::uint32_t>(v.idx());
      }
      out.faces.push_back(face);
    }
    return out;
  }

  [[nodiscard]] std::string note() const override {
    if (rejected_ == 0) return {};
    char text[96];
    std::snprintf(text, sizeof text, "OpenMesh rejected %zu input faces (complex edges)",
                  rejected_);
    return text;
  }

 private:
  Mesh mesh_;
  std::size_t target_faces_;
  std::size_t rejected_ = 0;
};

}  // namespace

std::unique_ptr<PreparedRun> prepare_openmesh(const core::TriMesh& input,
                                              std::size_t target_faces) {
  return std::make_unique<OpenMeshRun>(input, target_faces);
}

}  // namespace booth::bench
