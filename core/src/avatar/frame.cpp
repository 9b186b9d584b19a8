// SPDX-License-Identifier: Apache-2.0
#include "booth/core/frame.hpp"

#include <stdexcept>
#include <string>

namespace booth::core {

Vec3d axis_vector(config::Axis axis) {
  Vec3d v = Vec3d::Zero();
  v[axis.index] = static_cast<double>(axis.sign);
  return v;
}

Eigen::Affine3d booth_frame_transform(config::Axis up, config::Axis front,
                                      config::LengthUnit units) {
  if (up.index == front.index) {
    throw std::invalid_argument("booth frame: up = " + config::to_string(up) + ", front = " +
                                config::to_string(front) + ": must be on different axes");
  }
  const Vec3d u = axis_vector(up);
  const Vec3d f = axis_vector(front);
  // Rows: the new x, y, z in the old frame. x = y cross z keeps it right-handed (det = +1).
  Eigen::Matrix3d r;
  r.row(0) = u.cross(f).transpose();
  r.row(1) = u.transpose();
  r.row(2) = f.transpose();
  Eigen::Affine3d t = Eigen::Affine3d::Identity();
  t.linear() = config::metres_per_unit(units) * r;
  return t;
}

void apply_transform(TriMesh& mesh, const Eigen::Affine3d& transform) {
  if (!(transform.linear().determinant() > 0.0)) {
    throw std::invalid_argument(
        "apply_transform: the linear part reflects or collapses (det <= 0): faces would turn "
        "inside out");
  }
  for (Vec3f& p : mesh.positions) p = (transform * p.cast<double>()).cast<float>();
}

Eigen::Affine3d to_booth_frame(TriMesh& mesh, config::Axis up, config::Axis front,
                               config::LengthUnit units) {
  const Eigen::Affine3d t = booth_frame_transform(up, front, units);
  apply_transform(mesh, t);
  return t;
}

}  // namespace booth::core
