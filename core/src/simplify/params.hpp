// SPDX-License-Identifier: Apache-2.0
#pragma once
// The simplifier's parameters checked against the mesh, and the face count they ask for
// (simplify.cpp's; private to core/src/simplify/).
#include <cstddef>

#include "booth/core/simplify.hpp"

namespace booth::core::simplify_parts {

// Throws std::invalid_argument "simplify: <what>" for parameters out of their range
// (simplify.hpp gives them), per-vertex inputs (preserve, locked, colours) not of `vertices`
// entries, or a mesh of no faces.
void validate(const SimplifyParams& params, std::size_t vertices, std::size_t faces);
// The face count to stop at: target_faces, or the input's `faces` less the rate (validated).
[[nodiscard]] std::size_t target_face_count(const SimplifyParams& params, std::size_t faces);

}  // namespace booth::core::simplify_parts
