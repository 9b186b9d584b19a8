// SPDX-License-Identifier: Apache-2.0
#pragma once
// The Garland-Heckbert error quadric of the simplifier's placement (simplify.cpp's; private to
// core/src/simplify/): planes summed into a symmetric 4x4 matrix, and the point that minimises
// the summed squared distances near a given one.
#include <Eigen/Eigenvalues>
#include <cmath>

#include "booth/core/mesh.hpp"

namespace booth::core::simplify_parts {

// Symmetric 4x4 quadric, stored as its 10 distinct entries.
struct Quadric {
  double a[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};  // xx xy xz xw yy yz yw zz zw ww
  // Adds w times the squared distance to the plane n.x + d = 0 (n of unit length).
  void add_plane(const Vec3d& n, double d, double w) {
    const double p[4] = {n.x(), n.y(), n.z(), d};
    int k = 0;
    for (int i = 0; i < 4; ++i) {
      for (int j = i; j < 4; ++j) a[k++] += w * p[i] * p[j];
    }
  }
  void add(const Quadric& o) {
    for (int i = 0; i < 10; ++i) a[i] += o.a[i];
  }
  // The minimiser nearest p: the quadric's minimum along the directions it constrains, p's own
  // coordinate along those it does not (eigenvalues below kRank times the largest count as zero;
  // Lindstrom's truncated pseudo-inverse). On a flat or a cylindrical patch the plain inverse does
  // not exist, so the vertex would stay where it is; this way it still moves onto the planes'
  // common line or surface, and never slides along the surface. False when the quadric is empty
  // or the result not finite.
  [[nodiscard]] bool minimiser_near(const Vec3d& p, Vec3d& out) const {
    constexpr double kRank = 1e-3;
    Eigen::Matrix3d m;
    m << a[0], a[1], a[2], a[1], a[4], a[5], a[2], a[5], a[7];
    const Vec3d b(-a[3], -a[6], -a[8]);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(m);
    const Vec3d lambda = eig.eigenvalues();  // ascending
    if (!(lambda(2) > 0.0) || !std::isfinite(lambda(2))) return false;
    const Vec3d r = b - m * p;
    out = p;
    for (int i = 0; i < 3; ++i) {
      if (lambda(i) <= kRank * lambda(2)) continue;
      const Vec3d e = eig.eigenvectors().col(i);
      out += (e.dot(r) / lambda(i)) * e;
    }
    return std::isfinite(out.x()) && std::isfinite(out.y()) && std::isfinite(out.z());
  }
};

}  // namespace booth::core::simplify_parts
