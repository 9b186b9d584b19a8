// SPDX-License-Identifier: Apache-2.0
#pragma once
// The simplifiers the benchmark compares, behind one small interface, so that the harness times
// exactly the same span for each: prepare() (untimed) converts the input into the library's own
// mesh type, run() is the timed simplification call, result() (untimed) converts back.
//
// One source file per library: methods_booth.cpp, methods_cgal.cpp, methods_openmesh.cpp,
// methods_meshopt.cpp.

#include <cstddef>
#include <memory>
#include <span>
#include <string>

#include "booth/core/mesh.hpp"
#include "booth/core/simplify.hpp"

namespace booth::bench {

class PreparedRun {
 public:
  virtual ~PreparedRun() = default;
  // The simplification call alone. Called once.
  virtual void run() = 0;
  // The output as a TriMesh (library garbage collection and conversion included). Called once,
  // after run().
  virtual core::TriMesh result() = 0;
  // What the library reported beyond the mesh (stopped early, its own error estimate), or empty.
  [[nodiscard]] virtual std::string note() const { return {}; }
};

// booth::core::simplify with `params` (target set by the caller); `preserve` must outlive the run.
std::unique_ptr<PreparedRun> prepare_booth(const core::TriMesh& input,
                                           const core::SimplifyParams& params);

// CGAL Surface_mesh_simplification::edge_collapse to at most target_faces faces, on a
// Surface_mesh over Simple_cartesian<double>, with Lindstrom-Turk cost and placement (CGAL's
// default) or Garland-Heckbert plane quadrics (GarlandHeckbert_plane_policies).
enum class CgalPolicy { kLindstromTurk, kGarlandHeckbert };
std::unique_ptr<PreparedRun> prepare_cgal(const core::TriMesh& input, std::size_t target_faces,
                                          CgalPolicy policy);

// OpenMesh Decimater with ModQuadric (no error bound), decimate_to_faces(0, target_faces).
std::unique_ptr<PreparedRun> prepare_openmesh(const core::TriMesh& input, std::size_t target_faces);

// meshoptimizer's meshopt_simplify with 3 * target_faces indices and target_error 1 (the extent of
// the mesh, so the count decides); the note reports its result_error (relative to the extent).
std::unique_ptr<PreparedRun> prepare_meshopt(const core::TriMesh& input, std::size_t target_faces);

}  // namespace booth::bench
