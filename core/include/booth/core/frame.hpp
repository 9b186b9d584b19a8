// SPDX-License-Identifier: Apache-2.0
#pragma once
// The booth's frame and the conversion of meshes made in other conventions.
//
// The booth's convention, for every mesh it hands on: metres, +Y up, facing +Z, right-handed
// (so +X = Y x Z). A mesh from elsewhere says its convention with an up axis, a front axis and a
// unit (config::Axis, config::LengthUnit: "+z", "-y", "mm"), as a body template's TOML or the
// `--up/--front/--units` flags do. Both axes are signed coordinate axes, so the rotation is a
// signed permutation: exact in floating point, and always a proper rotation (the third axis
// follows from the two), so faces keep their orientation.

#include <Eigen/Geometry>

#include "booth/config/body_template.hpp"
#include "booth/core/mesh.hpp"

namespace booth::core {

// The unit vector of a signed axis.
[[nodiscard]] Vec3d axis_vector(config::Axis axis);

// The similarity p' = s R p that takes a mesh with these up and front axes and units into the
// booth's frame: R maps `up` to +Y and `front` to +Z, s = metres per unit. Throws
// std::invalid_argument when up and front are on the same axis.
[[nodiscard]] Eigen::Affine3d booth_frame_transform(config::Axis up, config::Axis front,
                                                    config::LengthUnit units);

// Applies a transform to every position (in double, rounded once to float). The linear part
// must not reflect (det > 0), or faces would turn inside out: std::invalid_argument otherwise.
void apply_transform(TriMesh& mesh, const Eigen::Affine3d& transform);

// Converts a mesh into the booth's frame in place; returns the transform applied.
Eigen::Affine3d to_booth_frame(TriMesh& mesh, config::Axis up, config::Axis front,
                               config::LengthUnit units);

}  // namespace booth::core
