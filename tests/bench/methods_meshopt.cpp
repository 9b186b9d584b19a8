// SPDX-License-Identifier: Apache-2.0
#include <meshoptimizer.h>

#include <cstdio>
#include <vector>

#include "methods.hpp"

namespace booth::bench {
namespace {

class MeshoptRun final : public PreparedRun {
 public:
  MeshoptRun(const core::TriMesh& input, std::size_t target_faces)
      : positions_(input.positions), target_faces_(target_faces) {
    indices_.reserve(3 * input.faces.size());
    for (const core::Face& t : input.faces) indices_.insert(indices_.end(), t.begin(), t.end());
    destination_.resize(indices_.size());
  }

  void run() override {
    // Vec3f is three packed floats (Eigen's fixed 3-vectors are not padded).
    static_assert(sizeof(core::Vec3f) == 3 * sizeof(float));
    index_count_ = meshopt_simplify(
        destination_.data(), indices_.data(), indices_.size(), positions_.data()->data(),
        positions_.size(), sizeof(core::Vec3f), 3 * target_faces_, 1.0f, 0, &result_error_);
  }

  core::TriMesh result() override {
    core::TriMesh out;
    out.positions = positions_;
    out.faces.resize(index_count_ / 3);
    for (std::size_t f = 0; f < out.faces.size(); ++f) {
      out.faces[f] = {destination_[3 * f], destination_[3 * f + 1], destination_[3 * f + 2]};
    }
    core::remove_unreferenced_vertices(out);
    return out;
  }

  [[nodiscard]] std::string note() const override {
    char text[96];
    std::snprintf(text, sizeof text, "result_error %.3g (of the extent; target_error 1)",
                  static_cast<double>(result_error_));
    return text;
  }

 private:
  std::vector<core::Vec3f> positions_;
  std::vector<unsigned int> indices_;
  std::vector<unsigned int> destination_;
  std::size_t target_faces_;
  std::size_t index_count_ = 0;
  float result_error_ = 0.0f;
};

}  // namespace

std::unique_ptr<PreparedRun> prepare_meshopt(const core::TriMesh& input, std::size_t target_faces) {
  return std::make_unique<MeshoptRun>(input, target_faces);
}

}  // namespace booth::bench
