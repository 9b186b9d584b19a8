// SPDX-License-Identifier: Apache-2.0
#pragma once
// The steps of the FCF fusion (fuse(), fusion.cpp) that cross files: step 1, the band next to a
// loop (band.cpp); step 2, a band on the strip (strip.cpp); step 3, the merge (overlay.cpp).
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <unordered_map>
#include <vector>

#include "booth/core/fusion.hpp"
#include "booth/core/topology.hpp"

namespace booth::core::fusion_steps {

inline constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;

inline double wrap(double a) {
  return std::remainder(a, kTwoPi);
}  // into [-pi, pi]
// x moved by whole turns to within half a turn of r.
inline double near_to(double x, double r) {
  return x + kTwoPi * std::round((r - x) / kTwoPi);
}

inline std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) {
  return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
}

inline double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
  return (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x());
}

inline Eigen::Vector3d barycentric(const std::array<Eigen::Vector2d, 3>& c,
                                   const Eigen::Vector2d& p) {
  const double area = cross2(c[0], c[1], c[2]);
  return {cross2(c[1], c[2], p) / area, cross2(c[2], c[0], p) / area, cross2(c[0], c[1], p) / area};
}

// ---------------------------------------------------------------------------------------------
// Step 1: the band next to a loop.

struct Band {
  std::vector<Face> kept, faces;         // input indexing
  std::vector<std::uint32_t> rim, loop;  // the band's two boundary loops (A or B; the loop)
  std::size_t rings = 0;
};

// A mesh's connectivity in flat arrays, built once per side and shared by the distances and
// every band tried: each vertex's neighbours (both ways round each face edge, so an interior
// edge appears twice: harmless to the searches), each vertex's faces, and for each face edge
// (f[i], f[i+1]) the face across it (kNone on the boundary). The input is a clean manifold
// (check_input), so an edge has at most one face on each side.
struct Links {
  std::vector<std::uint32_t> adj_start, adj;  // vertex -> neighbours
  std::vector<std::uint32_t> vf_start, vf;    // vertex -> faces
  std::vector<std::uint32_t> across;          // 3 f + i -> face across edge i of f
};

[[nodiscard]] Links make_links(const TriMesh& mesh);

// Distance from the loop along the edges (Dijkstra), mesh units.
[[nodiscard]] std::vector<double> edge_distance(const TriMesh& mesh, const Links& links,
                                                const BoundaryLoop& loop);

// Ring distance over the links (the public ring_distance, fusion.cpp, without building the
// adjacency again).
[[nodiscard]] std::vector<std::size_t> ring_distance(const Links& links, std::size_t vertices,
                                                     const BoundaryLoop& loop);

// The band of faces with a vertex whose `dist` is below `limit`, when it is an annulus whose
// boundaries have no chord (an edge between two of a boundary's vertices that is not on it: it
// would lie along a side of the strip) and what is left is one clean piece with one loop.
[[nodiscard]] std::optional<Band> make_band(const TriMesh& mesh, const Links& links,
                                            const BoundaryLoop& loop,
                                            const std::vector<double>& dist, double limit,
                                            const std::vector<std::size_t>& rings);

// ---------------------------------------------------------------------------------------------
// Step 2: a band on the strip.

struct Axis {
  Vec3d c, e1, e2;
  [[nodiscard]] double angle(const Vec3d& x) const {
    return std::atan2((x - c).dot(e2), (x - c).dot(e1));
  }
};

struct Strip {
  std::vector<std::uint32_t> global;  // local -> input vertex
  std::vector<Vec3d> pos;
  std::vector<double> th, y, psi;
  std::vector<Face> faces;                               // local
  std::vector<std::uint8_t> side;                        // 0 interior, 1 loop, 2 rim
  std::vector<std::array<std::uint32_t, 2>> edges;       // (u < v)
  std::vector<std::array<std::uint32_t, 3>> face_edges;  // edge of (f[i], f[i+1])
  std::unordered_map<std::uint64_t, std::uint32_t> edge_id;
  int sigma = 1;  // orientation of the faces in (th, y)

  [[nodiscard]] double jump(std::uint32_t u, std::uint32_t v) const {
    return kTwoPi * std::round((psi[v] - psi[u]) / kTwoPi);
  }
  // Vertex v's angle seen from u across their edge.
  [[nodiscard]] double th_from(std::uint32_t u, std::uint32_t v) const {
    return th[v] - jump(u, v);
  }
  [[nodiscard]] std::array<Eigen::Vector2d, 3> corners(std::size_t f) const {
    const Face& t = faces[f];
    return {Eigen::Vector2d(th[t[0]], y[t[0]]), Eigen::Vector2d(th_from(t[0], t[1]), y[t[1]]),
            Eigen::Vector2d(th_from(t[0], t[2]), y[t[2]])};
  }
};

// Floater's mean value map of the band onto the strip; nullopt if a triangle folds.
[[nodiscard]] std::optional<Strip> map_band(const TriMesh& mesh, const Band& band, const Axis& axis,
                                            double y_rim, double y_loop, const char* what);

// Triangles of a strip bucketed by their bounding boxes.
struct Grid {
  int nx = 1, ny = 1;
  double y0 = 0.0, y1 = 1.0;
  std::vector<std::vector<std::uint32_t>> cells;
  std::vector<std::uint32_t> stamp;
  std::uint32_t now = 0;

  void build(const Strip& s) {
    const auto f = static_cast<double>(s.faces.size());
    nx = std::max(8, static_cast<int>(std::sqrt(f * 16.0)));
    ny = std::max(2, static_cast<int>(f / nx) + 1);
    y0 = *std::min_element(s.y.begin(), s.y.end());
    y1 = *std::max_element(s.y.begin(), s.y.end()) + 1e-9;
    cells.assign(static_cast<std::size_t>(nx * ny), {});
    stamp.assign(s.faces.size(), 0);
    for (std::size_t t = 0; t < s.faces.size(); ++t) {
      const auto c = s.corners(t);
      visit_box(c, [&](std::size_t cell) { cells[cell].push_back(static_cast<std::uint32_t>(t)); });
    }
  }
  template <class F>
  void visit_box(const std::array<Eigen::Vector2d, 3>& c, F&& f) const {
    const double lo = std::min({c[0].x(), c[1].x(), c[2].x()});
    const double hi = std::max({c[0].x(), c[1].x(), c[2].x()});
    const double ylo = std::min({c[0].y(), c[1].y(), c[2].y()});
    const double yhi = std::max({c[0].y(), c[1].y(), c[2].y()});
    visit(lo, hi, ylo, yhi, f);
  }
  template <class F>
  void visit(double lo, double hi, double ylo, double yhi, F&& f) const {
    const double shift = wrap(lo) - lo;
    const double cw = kTwoPi / nx;
    const auto ix0 = static_cast<long>(std::floor((lo + shift + std::numbers::pi) / cw));
    const auto ix1 =
        std::min(ix0 + nx - 1, static_cast<long>(std::floor((hi + shift + std::numbers::pi) / cw)));
    const double ch = (y1 - y0) / ny;
    const int iy0 = std::clamp(static_cast<int>(std::floor((ylo - y0) / ch)), 0, ny - 1);
    const int iy1 = std::clamp(static_cast<int>(std::floor((yhi - y0) / ch)), 0, ny - 1);
    for (long ix = ix0; ix <= ix1; ++ix) {
      const long cx = ((ix % nx) + nx) % nx;
      for (int iy = iy0; iy <= iy1; ++iy) f(static_cast<std::size_t>(cx * ny + iy));
    }
  }
  // Each triangle near the box once.
  template <class F>
  void triangles(double lo, double hi, double ylo, double yhi, F&& f) {
    ++now;
    visit(lo, hi, ylo, yhi, [&](std::size_t cell) {
      for (std::uint32_t t : cells[cell]) {
        if (stamp[t] != now) {
          stamp[t] = now;
          f(t);
        }
      }
    });
  }
};

// The 3D point of a strip at (th, y): in the triangle that holds it (the best one if rounding
// leaves it just outside all of them), barycentric clamped to it.
[[nodiscard]] Vec3d locate(const Strip& s, Grid& g, double th, double y);

// ---------------------------------------------------------------------------------------------
// Step 3: the merge.

enum class Kind : std::uint8_t { kH1, kH2, kCross, kSeam1, kSeam2 };

struct HcVertex {
  Kind kind = Kind::kH1;
  std::uint32_t src = kNone;  // local vertex of H1 / H2 for kH1 / kH2
  double th = 0.0, y = 0.0;
  Vec3d v1 = Vec3d::Zero(), v2 = Vec3d::Zero();
  // For a point on an edge of H1 (kCross, kSeam1) or of H2 (kCross, kSeam2): the edge and the
  // parameter along it from its smaller end.
  std::uint32_t e1 = kNone, e2 = kNone;
  double t1 = 0.0;
  bool dead = false;  // merged into another vertex
  bool both = false;  // has both positions already
};

struct Hc {
  std::vector<HcVertex> v;
  std::vector<Face> faces;
};

// The original variant: the overlay of H1 and H2, every cell triangulated.
[[nodiscard]] Hc overlay(const Strip& h1, const Strip& h2, Grid& g1, Grid& g2);

// The improved variant: H1 below the seam, H2 above it, the two rows of seam crossings merged.
[[nodiscard]] Hc seam_merge(const Strip& h1, const Strip& h2, Grid& g1, Grid& g2);

}  // namespace booth::core::fusion_steps
