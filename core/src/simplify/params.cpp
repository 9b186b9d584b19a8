// SPDX-License-Identifier: Apache-2.0
#include "params.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace booth::core::simplify_parts {
namespace {

// A per-vertex input given (non-empty) for another number of vertices.
void check_per_vertex(std::size_t given, std::size_t vertices, const char* what) {
  if (given != 0 && given != vertices) {
    throw std::invalid_argument("simplify: " + std::to_string(given) + " " + what + " for " +
                                std::to_string(vertices) + " vertices");
  }
}

}  // namespace

void validate(const SimplifyParams& params, std::size_t vertices, std::size_t faces) {
  if (params.target_faces.has_value() == params.rate.has_value()) {
    throw std::invalid_argument("simplify: give exactly one of a target face count and a rate");
  }
  if (params.rate && !(*params.rate >= 0.0 && *params.rate < 1.0)) {
    throw std::invalid_argument("simplify: rate " + std::to_string(*params.rate) +
                                " is out of range: must be in [0, 1)");
  }
  if (!(params.max_normal_change_deg > 0.0 && params.max_normal_change_deg <= 180.0)) {
    throw std::invalid_argument("simplify: max_normal_change_deg " +
                                std::to_string(params.max_normal_change_deg) +
                                " is out of range: must be in (0, 180]");
  }
  if (!(params.curvature_weight >= 0.0) || !std::isfinite(params.curvature_weight)) {
    throw std::invalid_argument("simplify: curvature_weight must be a finite number >= 0");
  }
  check_per_vertex(params.preserve.size(), vertices, "preserve weights");
  check_per_vertex(params.locked.size(), vertices, "lock flags");
  check_per_vertex(params.colours.size(), vertices, "colours");
  if (!(params.colour_weight >= 0.0) || !std::isfinite(params.colour_weight)) {
    throw std::invalid_argument("simplify: colour_weight must be a finite number >= 0");
  }
  if (faces == 0) throw std::invalid_argument("simplify: the mesh has no faces");
}

std::size_t target_face_count(const SimplifyParams& params, std::size_t faces) {
  if (params.target_faces) return *params.target_faces;
  return static_cast<std::size_t>(std::llround(static_cast<double>(faces) * (1.0 - *params.rate)));
}

}  // namespace booth::core::simplify_parts
