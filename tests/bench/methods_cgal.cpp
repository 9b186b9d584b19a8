// SPDX-License-Identifier: Apache-2.0
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/GarlandHeckbert_plane_policies.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>

#include <cstdio>
#include <vector>

#include "methods.hpp"

namespace booth::bench {
namespace {

using K = CGAL::Simple_cartesian<double>;
using Mesh = CGAL::Surface_mesh<K::Point_3>;
namespace SMS = CGAL::Surface_mesh_simplification;

// Stops at a face count. CGAL 5.5's Count_stop_predicate counts edges (Face_count_stop_predicate
// came with 5.6); counting faces directly gives every method the same target on any mesh, open
// or closed. Surface_mesh::number_of_faces() excludes the removed faces and is O(1) (the BGL
// num_faces() counts removed faces too).
class FaceCountStop {
 public:
  explicit FaceCountStop(std::size_t target_faces) : target_faces_(target_faces) {}

  template <typename FT, typename Profile>
  bool operator()(const FT& /*current_cost*/, const Profile& profile,
                  std::size_t /*initial_edge_count*/, std::size_t /*current_edge_count*/) const {
    return profile.surface_mesh().number_of_faces() <= target_faces_;
  }

 private:
  std::size_t target_faces_;
};

class CgalRun final : public PreparedRun {
 public:
  CgalRun(const core::TriMesh& input, std::size_t target_faces, CgalPolicy policy)
      : target_faces_(target_faces), policy_(policy) {
    using Size = Mesh::size_type;  // 32-bit indices
    mesh_.reserve(static_cast<Size>(input.positions.size()),
                  static_cast<Size>(3 * input.faces.size() / 2),
                  static_cast<Size>(input.faces.size()));
    std::vector<Mesh::Vertex_index> handles;
    handles.reserve(input.positions.size());
    for (const core::Vec3f& p : input.positions) {
      handles.push_back(mesh_.add_vertex(K::Point_3(p.x(), p.y(), p.z())));
    }
    for (const core::Face& t : input.faces) {
      if (mesh_.add_face(handles[t[0]], handles[t[1]], handles[t[2]]) == Mesh::null_face()) {
        ++rejected_;
      }
    }
  }

  void run() override {
    const FaceCountStop stop(target_faces_);
    if (policy_ == CgalPolicy::kLindstromTurk) {
      removed_edges_ = SMS::edge_collapse(mesh_, stop);
    } else {
      // The policies' constructor computes the per-vertex quadrics: part of the timed call.
      SMS::GarlandHeckbert_plane_policies<Mesh, K> policies(mesh_);
      removed_edges_ = SMS::edge_collapse(
          mesh_, stop,
          CGAL::parameters::get_cost(policies.get_cost()).get_placement(policies.get_placement()));
    }
  }

  core::TriMesh result() override {
    mesh_.collect_garbage();
    core::TriMesh out;
    out.positions.reserve(mesh_.number_of_vertices());
    for (const Mesh::Vertex_index v : mesh_.vertices()) {
      const K::Point_3& p = mesh_.point(v);
      out.positions.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                 static_cast<float>(p.z()));
    }
    out.faces.reserve(mesh_.number_of_faces());
    for (const Mesh::Face_index f : mesh_.faces()) {
      core::Face face{};
      std::size_t i = 0;
      for (const Mesh::Vertex_index v : CGAL::vertices_around_face(mesh_.halfedge(f), mesh_)) {
        face[i++] = static_cast<std::uint32_t>(v);
      }
      out.faces.push_back(face);
    }
    return out;
  }

  [[nodiscard]] std::string note() const override {
    char text[128];
    std::snprintf(text, sizeof text, "%d edges collapsed", removed_edges_);
    std::string out = text;
    if (rejected_ > 0) {
      std::snprintf(text, sizeof text, "; CGAL rejected %zu input faces", rejected_);
      out += text;
    }
    return out;
  }

 private:
  Mesh mesh_;
  std::size_t target_faces_;
  CgalPolicy policy_;
  std::size_t rejected_ = 0;
  int removed_edges_ = 0;
};

}  // namespace

std::unique_ptr<PreparedRun> prepare_cgal(const core::TriMesh& input, std::size_t target_faces,
                                          CgalPolicy policy) {
  return std::make_unique<CgalRun>(input, target_faces, policy);
}

}  // namespace booth::bench
