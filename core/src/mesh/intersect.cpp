// SPDX-License-Identifier: Apache-2.0
#include "booth/core/intersect.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace booth::core {
namespace {

// Six times the signed volume of the tetrahedron abcd: > 0 when d is on the side of abc that
// its normal (b - a) x (c - a) points to.
double orient(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
  return (b - a).cross(c - a).dot(d - a);
}

// The segment pq crosses the triangle abc strictly: its ends on opposite sides of the plane,
// the line through it passing strictly inside the triangle (all three edges seen the same way).
bool segment_crosses(const Vec3d& p, const Vec3d& q, const Vec3d& a, const Vec3d& b,
                     const Vec3d& c) {
  const double dp = orient(a, b, c, p);
  const double dq = orient(a, b, c, q);
  if (!((dp > 0.0 && dq < 0.0) || (dp < 0.0 && dq > 0.0))) return false;
  const double s1 = orient(p, q, a, b);
  const double s2 = orient(p, q, b, c);
  const double s3 = orient(p, q, c, a);
  return (s1 > 0.0 && s2 > 0.0 && s3 > 0.0) || (s1 < 0.0 && s2 < 0.0 && s3 < 0.0);
}

bool faces_intersect(const TriMesh& m, const Face& f, const Face& g) {
  std::array<Vec3d, 3> p;
  std::array<Vec3d, 3> q;
  for (std::size_t i = 0; i < 3; ++i) {
    p[i] = m.positions[f[i]].cast<double>();
    q[i] = m.positions[g[i]].cast<double>();
  }
  int shared = 0;
  std::size_t fi = 0;
  std::size_t gj = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) {
      if (f[i] == g[j]) {
        ++shared;
        fi = i;
        gj = j;
      }
    }
  }
  // Two different vertices at one place: the faces touch there (a pinch split by repair).
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) {
      if (f[i] != g[j] && p[i] == q[j]) return true;
    }
  }
  if (shared == 0) {
    for (std::size_t i = 0; i < 3; ++i) {
      if (segment_crosses(p[i], p[(i + 1) % 3], q[0], q[1], q[2])) return true;
      if (segment_crosses(q[i], q[(i + 1) % 3], p[0], p[1], p[2])) return true;
    }
    return false;
  }
  if (shared == 1) {
    // The edges opposite the common vertex: any other crossing would run through that vertex.
    return segment_crosses(p[(fi + 1) % 3], p[(fi + 2) % 3], q[0], q[1], q[2]) ||
           segment_crosses(q[(gj + 1) % 3], q[(gj + 2) % 3], p[0], p[1], p[2]);
  }
  if (shared == 2) {
    // Folded onto each other: the far vertices on the same side of the common edge, the two
    // faces (consistently oriented, so normals opposite when folded flat) coplanar.
    std::size_t pf = 0;
    std::size_t qg = 0;
    for (std::size_t i = 0; i < 3; ++i) {
      if (f[i] != g[0] && f[i] != g[1] && f[i] != g[2]) pf = i;
      if (g[i] != f[0] && g[i] != f[1] && g[i] != f[2]) qg = i;
    }
    const Vec3d a = p[(pf + 1) % 3];
    const Vec3d e = (p[(pf + 2) % 3] - a).normalized();
    Vec3d u = p[pf] - a;
    Vec3d v = q[qg] - a;
    u -= u.dot(e) * e;
    v -= v.dot(e) * e;
    const double lu = u.norm();
    const double lv = v.norm();
    if (!(lu > 0.0) || !(lv > 0.0)) return false;
    return u.dot(v) / (lu * lv) > std::cos(1e-6);
  }
  return false;  // the same three vertices: a duplicate face (check_topology's business)
}

struct Box {
  Vec3d lo = Vec3d::Constant(std::numeric_limits<double>::infinity());
  Vec3d hi = Vec3d::Constant(-std::numeric_limits<double>::infinity());
  void add(const Vec3d& x) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  [[nodiscard]] bool meets(const Box& o) const {
    return (lo.array() <= o.hi.array()).all() && (o.lo.array() <= hi.array()).all();
  }
};

Box box_of(const TriMesh& m, const Face& f) {
  Box b;
  for (const std::uint32_t v : f) b.add(m.positions[v].cast<double>());
  return b;
}

}  // namespace

IntersectionReport self_intersections(const TriMesh& mesh, std::span<const std::uint32_t> faces) {
  const auto t0 = std::chrono::steady_clock::now();
  IntersectionReport r;
  const std::size_t nf = mesh.face_count();
  std::vector<std::uint8_t> asked(nf, 0);
  Box region;
  double edges = 0.0;
  std::size_t edge_count = 0;
  for (const std::uint32_t f : faces) {
    if (f >= nf) {
      throw std::out_of_range("self_intersections: face " + std::to_string(f) + " of a mesh of " +
                              std::to_string(nf) + " faces");
    }
    const Face& t = mesh.faces[f];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || asked[f] != 0) continue;
    asked[f] = 1;
    ++r.faces_checked;
    for (std::size_t i = 0; i < 3; ++i) {
      const Vec3d a = mesh.positions[t[i]].cast<double>();
      region.add(a);
      edges += (mesh.positions[t[(i + 1) % 3]].cast<double>() - a).norm();
      ++edge_count;
    }
  }
  if (r.faces_checked == 0) return r;
  // The grid: cells about two mean edges wide, at most 256 along an axis, and coarser where
  // that would make more than 2^21 cells (the candidates change, the pairs found do not).
  const Vec3d extent = (region.hi - region.lo).cwiseMax(1e-12);
  double cell = std::max(2.0 * edges / static_cast<double>(edge_count), extent.maxCoeff() / 256.0);
  std::array<long, 3> n{};
  for (;;) {
    for (int k = 0; k < 3; ++k) {
      n[k] = std::max(1L, static_cast<long>(std::ceil(extent[k] / cell)));
    }
    if (n[0] * n[1] * n[2] <= (1L << 21)) break;
    cell *= 2.0;
  }
  auto visit = [&](const Box& b, auto&& fn) {
    std::array<long, 3> lo{};
    std::array<long, 3> hi{};
    for (int k = 0; k < 3; ++k) {
      lo[k] =
          std::clamp(static_cast<long>(std::floor((b.lo[k] - region.lo[k]) / cell)), 0L, n[k] - 1);
      hi[k] =
          std::clamp(static_cast<long>(std::floor((b.hi[k] - region.lo[k]) / cell)), 0L, n[k] - 1);
    }
    for (long x = lo[0]; x <= hi[0]; ++x) {
      for (long y = lo[1]; y <= hi[1]; ++y) {
        for (long z = lo[2]; z <= hi[2]; ++z)
          fn(static_cast<std::size_t>((x * n[1] + y) * n[2] + z));
      }
    }
  };
  // The faces of each cell in one flat array (counted, then placed: no list per cell).
  std::vector<Box> boxes(nf);
  std::vector<std::uint8_t> near(nf, 0);
  const auto cells = static_cast<std::size_t>(n[0] * n[1] * n[2]);
  std::vector<std::uint32_t> start(cells + 1, 0);
  for (std::size_t f = 0; f < nf; ++f) {
    const Face& t = mesh.faces[f];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    boxes[f] = box_of(mesh, t);
    if (!boxes[f].meets(region)) continue;
    near[f] = 1;
    if (asked[f] == 0) ++r.neighbours;
    visit(boxes[f], [&](std::size_t c) { ++start[c + 1]; });
  }
  for (std::size_t c = 0; c < cells; ++c) start[c + 1] += start[c];
  std::vector<std::uint32_t> in_cell(start[cells]);
  {
    std::vector<std::uint32_t> next(start.begin(), start.end() - 1);
    for (std::size_t f = 0; f < nf; ++f) {
      if (near[f] == 0) continue;
      visit(boxes[f], [&](std::size_t c) { in_cell[next[c]++] = static_cast<std::uint32_t>(f); });
    }
  }
  std::vector<std::uint32_t> seen(nf, std::numeric_limits<std::uint32_t>::max());
  for (std::size_t a = 0; a < nf; ++a) {
    if (asked[a] == 0) continue;
    visit(boxes[a], [&](std::size_t c) {
      for (std::uint32_t k = start[c]; k < start[c + 1]; ++k) {
        const std::uint32_t b = in_cell[k];
        // Each pair once: an asked face meets the faces after it, and every other face.
        if (b == a || seen[b] == a || (asked[b] != 0 && b < a)) continue;
        seen[b] = static_cast<std::uint32_t>(a);
        if (!boxes[a].meets(boxes[b])) continue;
        ++r.tests;
        if (faces_intersect(mesh, mesh.faces[a], mesh.faces[b])) {
          ++r.pairs;
          r.found.push_back({static_cast<std::uint32_t>(std::min<std::size_t>(a, b)),
                             static_cast<std::uint32_t>(std::max<std::size_t>(a, b))});
        }
      }
    });
  }
  r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace booth::core
