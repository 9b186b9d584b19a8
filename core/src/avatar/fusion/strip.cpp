// SPDX-License-Identifier: Apache-2.0
// Step 2 of the FCF fusion (fusion.cpp): a band on the strip, Floater's mean value map of each
// side's band onto the strip [angle about the axis] x [0, 1], and points located on it.
#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <utility>

#include "steps.hpp"

namespace booth::core::fusion_steps {
namespace {

// A loop's angles, strictly monotonic, increasing with the angle about the axis: the unwrapped
// angle, made non-decreasing (a jagged rim turns back locally) and blended with a fifth of the
// arc length so that no two vertices share an angle; one whole turn from the first vertex.
std::vector<double> loop_angles(const std::vector<Vec3d>& p, const Axis& axis, const char* what) {
  const std::size_t n = p.size();
  std::vector<double> c(n + 1, 0.0), arc(n + 1, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    c[k + 1] = c[k] + wrap(axis.angle(p[(k + 1) % n]) - axis.angle(p[k]));
    arc[k + 1] = arc[k] + (p[(k + 1) % n] - p[k]).norm();
  }
  if (std::abs(std::abs(c[n]) - kTwoPi) > 1e-6) {
    throw FusionError(std::string("fuse: ") + what +
                      " does not wind once around the body's neck axis: align the head first");
  }
  const double dir = c[n] > 0.0 ? 1.0 : -1.0;
  std::vector<double> th(n);
  double run = 0.0;
  const double phi0 = axis.angle(p[0]);
  for (std::size_t k = 0; k < n; ++k) {
    run = std::clamp(std::max(run, dir * c[k]), 0.0, kTwoPi);
    th[k] = phi0 + dir * (0.8 * run + 0.2 * kTwoPi * arc[k] / arc[n]);
  }
  return th;
}

}  // namespace

// Floater's mean value map of the band onto the strip; nullopt if a triangle folds.
std::optional<Strip> map_band(const TriMesh& mesh, const Band& band, const Axis& axis, double y_rim,
                              double y_loop, const char* what) {
  Strip s;
  std::vector<std::uint32_t> local(mesh.vertex_count(), kNone);
  auto add = [&](std::uint32_t g) {
    if (local[g] == kNone) {
      local[g] = static_cast<std::uint32_t>(s.global.size());
      s.global.push_back(g);
      s.pos.push_back(mesh.positions[g].cast<double>());
    }
    return local[g];
  };
  for (const Face& f : band.faces) s.faces.push_back({add(f[0]), add(f[1]), add(f[2])});
  const std::size_t n = s.global.size();
  s.th.assign(n, 0.0);
  s.y.assign(n, 0.0);
  s.psi.assign(n, 0.0);
  s.side.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) s.psi[i] = axis.angle(s.pos[i]);
  auto boundary = [&](const std::vector<std::uint32_t>& loop, std::uint8_t side, double yv,
                      const char* name) {
    std::vector<Vec3d> p;
    for (std::uint32_t g : loop) p.push_back(mesh.positions[g].cast<double>());
    const std::vector<double> th = loop_angles(p, axis, name);
    for (std::size_t k = 0; k < loop.size(); ++k) {
      const std::uint32_t v = local[loop[k]];
      s.side[v] = side;
      s.th[v] = wrap(th[k]);  // th and psi agree on the boundary: the jumps are psi's
      s.psi[v] = s.th[v];
      s.y[v] = yv;
    }
  };
  const std::string rim_name = std::string(what) + "'s band rim";
  const std::string loop_name = std::string(what) + "'s loop";
  boundary(band.rim, 2, y_rim, rim_name.c_str());
  boundary(band.loop, 1, y_loop, loop_name.c_str());

  // Mean value weights w_ij = (tan(a/2) + tan(b/2)) / |x_i - x_j| (Floater 2003), the angles
  // at i of the two faces beside edge ij: positive, so the map of a disc is an embedding.
  std::vector<std::vector<std::pair<std::uint32_t, double>>> w(n);
  auto add_w = [&](std::uint32_t i, std::uint32_t j, double x) {
    for (auto& [k, v] : w[i]) {
      if (k == j) {
        v += x;
        return;
      }
    }
    w[i].emplace_back(j, x);
  };
  for (const Face& f : s.faces) {
    for (std::size_t c = 0; c < 3; ++c) {
      const std::uint32_t i = f[c], j = f[(c + 1) % 3], k = f[(c + 2) % 3];
      const Vec3d a = s.pos[j] - s.pos[i], b = s.pos[k] - s.pos[i];
      const double la = a.norm(), lb = b.norm();
      if (!(la > 0.0) || !(lb > 0.0)) return std::nullopt;
      const double angle = std::atan2(a.cross(b).norm(), a.dot(b));
      const double t = std::tan(0.5 * angle);
      add_w(i, j, t / la);
      add_w(i, k, t / lb);
    }
  }
  std::vector<std::uint32_t> unknown(n, kNone);
  std::uint32_t m = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (s.side[i] == 0) unknown[i] = m++;
  }
  if (m > 0) {
    std::vector<Eigen::Triplet<double>> trip;
    Eigen::VectorXd bt = Eigen::VectorXd::Zero(m), by = Eigen::VectorXd::Zero(m);
    for (std::size_t i = 0; i < n; ++i) {
      if (unknown[i] == kNone) continue;
      const auto r = static_cast<Eigen::Index>(unknown[i]);
      double sum = 0.0;
      for (const auto& [j, x] : w[i]) {
        sum += x;
        const double jump = s.jump(static_cast<std::uint32_t>(i), j);
        bt[r] -= x * jump;
        if (unknown[j] == kNone) {
          bt[r] += x * s.th[j];
          by[r] += x * s.y[j];
        } else {
          trip.emplace_back(r, static_cast<Eigen::Index>(unknown[j]), -x);
        }
      }
      trip.emplace_back(r, r, sum);
    }
    Eigen::SparseMatrix<double> a(m, m);
    a.setFromTriplets(trip.begin(), trip.end());
    Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
    lu.compute(a);
    if (lu.info() != Eigen::Success) return std::nullopt;
    const Eigen::VectorXd xt = lu.solve(bt);
    const Eigen::VectorXd xy = lu.solve(by);
    for (std::size_t i = 0; i < n; ++i) {
      if (unknown[i] == kNone) continue;
      s.th[i] = xt[static_cast<Eigen::Index>(unknown[i])];
      s.y[i] = xy[static_cast<Eigen::Index>(unknown[i])];
    }
  }
  // Embedding check: every triangle the same way round, none flat, and the jumps a closed
  // one-form (each triangle spans less than half a turn).
  int pos = 0, neg = 0;
  for (std::size_t f = 0; f < s.faces.size(); ++f) {
    const Face& t = s.faces[f];
    if (s.jump(t[0], t[1]) + s.jump(t[1], t[2]) + s.jump(t[2], t[0]) != 0.0) return std::nullopt;
    const auto c = s.corners(f);
    const double area = cross2(c[0], c[1], c[2]);
    if (area > 1e-14) {
      ++pos;
    } else if (area < -1e-14) {
      ++neg;
    } else {
      return std::nullopt;
    }
  }
  if (pos > 0 && neg > 0) return std::nullopt;
  s.sigma = pos > 0 ? 1 : -1;
  for (std::size_t f = 0; f < s.faces.size(); ++f) {
    std::array<std::uint32_t, 3> fe{};
    for (std::size_t i = 0; i < 3; ++i) {
      const std::uint32_t u = s.faces[f][i], v = s.faces[f][(i + 1) % 3];
      const auto [it, fresh] =
          s.edge_id.emplace(edge_key(u, v), static_cast<std::uint32_t>(s.edges.size()));
      if (fresh) s.edges.push_back({std::min(u, v), std::max(u, v)});
      fe[i] = it->second;
    }
    s.face_edges.push_back(fe);
  }
  return s;
}

// The 3D point of a strip at (th, y): in the triangle that holds it (the best one if rounding
// leaves it just outside all of them), barycentric clamped to it.
Vec3d locate(const Strip& s, Grid& g, double th, double y) {
  double best = -std::numeric_limits<double>::infinity();
  Vec3d at = Vec3d::Zero();
  auto test = [&](std::uint32_t t) {
    auto c = s.corners(t);
    const Eigen::Vector2d p(near_to(th, c[0].x()), y);
    Eigen::Vector3d b = barycentric(c, p);
    const double score = b.minCoeff();
    if (score > best) {
      best = score;
      b = b.cwiseMax(0.0);
      b /= b.sum();
      const Face& f = s.faces[t];
      at = b[0] * s.pos[f[0]] + b[1] * s.pos[f[1]] + b[2] * s.pos[f[2]];
    }
  };
  const double d = 1e-9;
  g.triangles(th - d, th + d, y - d, y + d, test);
  if (best < -1e-6) {
    for (std::uint32_t t = 0; t < s.faces.size(); ++t) test(t);
  }
  return at;
}

}  // namespace booth::core::fusion_steps
