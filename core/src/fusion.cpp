// SPDX-License-Identifier: Apache-2.0
#include "booth/core/fusion.hpp"

#include <Eigen/Sparse>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>
#include <optional>
#include <queue>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "booth/core/intersect.hpp"
#include "booth/core/topology.hpp"
#include "booth/core/untangle.hpp"
#include "fusion_zipper.hpp"

namespace booth::core {
namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kOverlap = 0.05;  // e of the header: how far each map reaches past the other
constexpr double kSeam = 0.5;      // the improved variant's middle line

double wrap(double a) {
  return std::remainder(a, kTwoPi);
}  // into [-pi, pi]
// x moved by whole turns to within half a turn of r.
double near_to(double x, double r) {
  return x + kTwoPi * std::round((r - x) / kTwoPi);
}

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) {
  return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
}

std::vector<std::uint32_t> sorted(std::vector<std::uint32_t> v) {
  std::sort(v.begin(), v.end());
  return v;
}

void check_input(const TriMesh& mesh, const BoundaryLoop& loop, const char* name) {
  const TopologyReport topo = check_topology(mesh);
  const std::string what = std::string("fuse: the ") + name;
  if (!topo.clean()) throw FusionError(what + " is not a clean 2-manifold: " + topo.summary());
  if (topo.components != 1) {
    throw FusionError(what + " has " + std::to_string(topo.components) +
                      " components, expected 1: " + topo.summary());
  }
  if (topo.boundary_loops != 1) {
    throw FusionError(what + " has " + std::to_string(topo.boundary_loops) +
                      " boundary loops, expected exactly 1 (its neck): " + topo.summary());
  }
  const std::vector<BoundaryLoop> loops = boundary_loops(mesh);
  if (sorted(loops[0].vertices) != sorted(loop.vertices)) {
    throw FusionError(what + "'s given loop (" + std::to_string(loop.vertices.size()) +
                      " vertices) is not its boundary loop (" +
                      std::to_string(loops[0].vertices.size()) + " vertices)");
  }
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

Links make_links(const TriMesh& mesh) {
  Links l;
  const std::size_t nv = mesh.vertex_count();
  const std::size_t nf = mesh.face_count();
  l.vf_start.assign(nv + 1, 0);
  for (const Face& f : mesh.faces) {
    for (const std::uint32_t v : f) ++l.vf_start[v + 1];
  }
  for (std::size_t v = 0; v < nv; ++v) l.vf_start[v + 1] += l.vf_start[v];
  l.vf.resize(l.vf_start[nv]);
  // Outgoing halfedges per vertex, in the same layout: corner c of face f at vertex f[c] is the
  // halfedge f[c] -> f[c + 1].
  std::vector<std::uint32_t> out_to(l.vf_start[nv]);
  {
    std::vector<std::uint32_t> next(l.vf_start.begin(), l.vf_start.end() - 1);
    for (std::size_t f = 0; f < nf; ++f) {
      for (std::size_t c = 0; c < 3; ++c) {
        const std::uint32_t v = mesh.faces[f][c];
        out_to[next[v]] = mesh.faces[f][(c + 1) % 3];
        l.vf[next[v]++] = static_cast<std::uint32_t>(f);
      }
    }
  }
  l.across.assign(3 * nf, kNone);
  l.adj_start.assign(nv + 1, 0);
  for (std::size_t v = 0; v < nv; ++v)
    l.adj_start[v + 1] = l.adj_start[v] + 2 * (l.vf_start[v + 1] - l.vf_start[v]);
  l.adj.resize(l.adj_start[nv]);
  std::vector<std::uint32_t> fill(l.adj_start.begin(), l.adj_start.end() - 1);
  for (std::size_t f = 0; f < nf; ++f) {
    for (std::size_t c = 0; c < 3; ++c) {
      const std::uint32_t a = mesh.faces[f][c], b = mesh.faces[f][(c + 1) % 3];
      l.adj[fill[a]++] = b;
      l.adj[fill[b]++] = a;
      // The face across a -> b holds b -> a.
      for (std::uint32_t k = l.vf_start[b]; k < l.vf_start[b + 1]; ++k) {
        if (out_to[k] == a) {
          l.across[3 * f + c] = l.vf[k];
          break;
        }
      }
    }
  }
  return l;
}

// Distance from the loop along the edges (Dijkstra), mesh units.
std::vector<double> edge_distance(const TriMesh& mesh, const Links& links,
                                  const BoundaryLoop& loop) {
  std::vector<double> d(mesh.vertex_count(), std::numeric_limits<double>::infinity());
  using Item = std::pair<double, std::uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (std::uint32_t v : loop.vertices) {
    d[v] = 0.0;
    queue.emplace(0.0, v);
  }
  while (!queue.empty()) {
    const auto [dv, v] = queue.top();
    queue.pop();
    if (dv > d[v]) continue;
    for (std::uint32_t k = links.adj_start[v]; k < links.adj_start[v + 1]; ++k) {
      const std::uint32_t w = links.adj[k];
      const double dw = dv + (mesh.positions[w] - mesh.positions[v]).cast<double>().norm();
      if (dw < d[w]) {
        d[w] = dw;
        queue.emplace(dw, w);
      }
    }
  }
  return d;
}

// Ring distance over the links (ring_distance below, without building the adjacency again).
std::vector<std::size_t> ring_distance(const Links& links, std::size_t vertices,
                                       const BoundaryLoop& loop) {
  std::vector<std::size_t> d(vertices, std::numeric_limits<std::size_t>::max());
  std::vector<std::uint32_t> queue;
  queue.reserve(vertices);
  for (std::uint32_t v : loop.vertices) {
    d[v] = 0;
    queue.push_back(v);
  }
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const std::uint32_t v = queue[head];
    for (std::uint32_t k = links.adj_start[v]; k < links.adj_start[v + 1]; ++k) {
      const std::uint32_t w = links.adj[k];
      if (d[w] == std::numeric_limits<std::size_t>::max()) {
        d[w] = d[v] + 1;
        queue.push_back(w);
      }
    }
  }
  return d;
}

// The band of faces with a vertex whose `dist` is below `limit`, when it is an annulus whose
// boundaries have no chord (an edge between two of a boundary's vertices that is not on it: it
// would lie along a side of the strip) and what is left is one clean piece with one loop.
std::optional<Band> make_band(const TriMesh& mesh, const Links& links, const BoundaryLoop& loop,
                              const std::vector<double>& dist, double limit,
                              const std::vector<std::size_t>& rings) {
  Band b;
  const std::size_t nf = mesh.face_count();
  std::vector<std::uint8_t> in(nf, 0);
  for (std::size_t f = 0; f < nf; ++f) {
    const Face& t = mesh.faces[f];
    in[f] = dist[t[0]] < limit || dist[t[1]] < limit || dist[t[2]] < limit;
  }
  // On a noisy scan such a band pinches (its rim touches itself at a vertex) or leaves islands
  // of kept faces inside it: grown over them until neither is left (a few rounds).
  std::vector<std::uint8_t> rim_edges(mesh.vertex_count(), 0);
  std::vector<std::uint32_t> comp(nf, kNone);
  std::vector<std::uint32_t> stack;
  for (int round = 0; round < 16; ++round) {
    bool changed = false;
    std::fill(rim_edges.begin(), rim_edges.end(), 0);
    for (std::size_t f = 0; f < nf; ++f) {
      for (std::size_t i = 0; i < 3; ++i) {
        const std::uint32_t g = links.across[3 * f + i];
        if (g != kNone && g < f) continue;  // each edge once: from its lower face
        const bool a = in[f] != 0;
        const bool c = g != kNone && in[g] != 0;
        if (a == c) continue;
        for (const std::uint32_t v : {mesh.faces[f][i], mesh.faces[f][(i + 1) % 3]}) {
          rim_edges[v] = static_cast<std::uint8_t>(std::min(rim_edges[v] + 1, 255));
        }
      }
    }
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
      if (rim_edges[v] <= 2) continue;
      for (std::uint32_t k = links.vf_start[v]; k < links.vf_start[v + 1]; ++k) {
        const std::uint32_t f = links.vf[k];
        if (in[f] == 0) {
          in[f] = 1;
          changed = true;
        }
      }
    }
    // Kept faces not connected (across edges) to the largest kept piece join the band.
    std::fill(comp.begin(), comp.end(), kNone);
    std::vector<std::size_t> sizes;
    for (std::size_t f0 = 0; f0 < nf; ++f0) {
      if (in[f0] != 0 || comp[f0] != kNone) continue;
      const auto c = static_cast<std::uint32_t>(sizes.size());
      std::size_t count = 0;
      stack.assign(1, static_cast<std::uint32_t>(f0));
      comp[f0] = c;
      while (!stack.empty()) {
        const std::uint32_t f = stack.back();
        stack.pop_back();
        ++count;
        for (std::size_t i = 0; i < 3; ++i) {
          const std::uint32_t g = links.across[3 * f + i];
          if (g != kNone && in[g] == 0 && comp[g] == kNone) {
            comp[g] = c;
            stack.push_back(g);
          }
        }
      }
      sizes.push_back(count);
    }
    if (sizes.empty()) return std::nullopt;
    const auto big =
        static_cast<std::uint32_t>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
    for (std::size_t f = 0; f < nf; ++f) {
      if (in[f] == 0 && comp[f] != big) {
        in[f] = 1;
        changed = true;
      }
    }
    if (!changed) break;
  }
  for (std::size_t f = 0; f < nf; ++f) (in[f] != 0 ? b.faces : b.kept).push_back(mesh.faces[f]);
  if (b.kept.empty()) return std::nullopt;
  // The kept part needs no check of its own: the input is a clean manifold in one piece, so the
  // faces round each vertex of the rim form one fan, the band's a part of it and the kept faces
  // the rest; one simple rim loop then joins all of the kept faces that touch it, and every kept
  // face reaches the rim: the kept part is one clean piece whose only boundary is the rim.
  TriMesh band;
  band.faces = b.faces;
  std::vector<std::uint32_t> to_band(mesh.vertex_count(), kNone);
  for (Face& f : band.faces) {
    for (std::uint32_t& v : f) {
      if (to_band[v] == kNone) {
        to_band[v] = static_cast<std::uint32_t>(band.positions.size());
        band.positions.push_back(mesh.positions[v]);
      }
      v = to_band[v];
    }
  }
  const TopologyReport tb = check_topology(band);
  if (!tb.clean() || tb.components != 1 || tb.boundary_loops != 2) return std::nullopt;
  if (tb.vertices + tb.faces != tb.edges) return std::nullopt;  // Euler characteristic 0
  std::vector<std::uint32_t> from_band(band.positions.size());
  for (std::size_t v = 0; v < to_band.size(); ++v) {
    if (to_band[v] != kNone) from_band[to_band[v]] = static_cast<std::uint32_t>(v);
  }
  std::vector<BoundaryLoop> loops = boundary_loops(band);
  for (BoundaryLoop& l : loops) {
    for (std::uint32_t& v : l.vertices) v = from_band[v];
  }
  const std::uint32_t first = loop.vertices[0];
  const bool first_is_loop = std::find(loops[0].vertices.begin(), loops[0].vertices.end(), first) !=
                             loops[0].vertices.end();
  b.loop = loops[first_is_loop ? 0 : 1].vertices;
  b.rim = loops[first_is_loop ? 1 : 0].vertices;
  std::vector<std::uint8_t> side(mesh.vertex_count(), 0);
  for (std::uint32_t v : b.loop) side[v] = 1;
  for (std::uint32_t v : b.rim) side[v] = 2;
  std::unordered_set<std::uint64_t> directed;
  for (const Face& f : b.faces) {
    for (std::size_t i = 0; i < 3; ++i) {
      directed.insert((static_cast<std::uint64_t>(f[i]) << 32) | f[(i + 1) % 3]);
    }
  }
  for (const Face& f : b.faces) {
    for (std::size_t i = 0; i < 3; ++i) {
      const std::uint32_t u = f[i], v = f[(i + 1) % 3];
      if (side[u] == 0 || side[u] != side[v]) continue;
      if (directed.count((static_cast<std::uint64_t>(v) << 32) | u) != 0) return std::nullopt;
    }
  }
  for (const Face& f : b.faces) {
    b.rings = std::max(b.rings, std::min({rings[f[0]], rings[f[1]], rings[f[2]]}) + 1);
  }
  return b;
}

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

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
  return (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x());
}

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

Eigen::Vector3d barycentric(const std::array<Eigen::Vector2d, 3>& c, const Eigen::Vector2d& p) {
  const double area = cross2(c[0], c[1], c[2]);
  return {cross2(c[1], c[2], p) / area, cross2(c[2], c[0], p) / area, cross2(c[0], c[1], p) / area};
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

// The side of the canonical edge (u < v) of strip m on which point p of strip q lies: +1 left or
// on it, -1 right. Always computed the same way for the same edge and point, so every test that
// uses it agrees (a point is in exactly one of two triangles sharing an edge).
int side_of(const Strip& m, std::uint32_t u, std::uint32_t v, const Strip& q, std::uint32_t p) {
  const Eigen::Vector2d a(m.th[u], m.y[u]);
  const Eigen::Vector2d b(m.th_from(u, v), m.y[v]);
  const Eigen::Vector2d x(near_to(q.th[p], a.x()), q.y[p]);
  return cross2(a, b, x) >= 0.0 ? 1 : -1;
}
// Left of the directed edge a -> b of m.
int left_of(const Strip& m, std::uint32_t a, std::uint32_t b, const Strip& q, std::uint32_t p) {
  return a < b ? side_of(m, a, b, q, p) : -side_of(m, b, a, q, p);
}
bool inside(const Strip& m, std::size_t t, const Strip& q, std::uint32_t p) {
  const Face& f = m.faces[t];
  for (std::size_t i = 0; i < 3; ++i) {
    if (left_of(m, f[i], f[(i + 1) % 3], q, p) != m.sigma) return false;
  }
  return true;
}

// A cell of the overlay (a convex polygon, its points sorted round it, several of them possibly
// on one line: the rim, a shared edge), triangulated by clipping ears, none of them flat.
void triangulate_cell(std::vector<std::pair<double, std::uint32_t>>& pts,
                      std::vector<Eigen::Vector2d>& at, int sigma, std::vector<Face>& out) {
  std::vector<std::size_t> order(pts.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return pts[a] < pts[b]; });
  if (sigma < 0) std::reverse(order.begin(), order.end());
  while (order.size() >= 3) {
    const std::size_t n = order.size();
    std::vector<double> area(n);
    double largest = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      area[i] = sigma * cross2(at[order[(i + n - 1) % n]], at[order[i]], at[order[(i + 1) % n]]);
      largest = std::max(largest, area[i]);
    }
    if (!(largest > 0.0)) return;  // what is left is flat
    // The smallest ear that is not flat: clipping a large one first could leave only points on
    // one line.
    std::size_t best = n;
    for (std::size_t i = 0; i < n; ++i) {
      if (area[i] > 1e-9 * largest && (best == n || area[i] < area[best])) best = i;
    }
    out.push_back({pts[order[(best + n - 1) % n]].second, pts[order[best]].second,
                   pts[order[(best + 1) % n]].second});
    order.erase(order.begin() + static_cast<std::ptrdiff_t>(best));
  }
}

Hc overlay(const Strip& h1, const Strip& h2, Grid& g1, Grid& g2) {
  Hc hc;
  std::vector<std::uint32_t> id1(h1.global.size(), kNone), id2(h2.global.size(), kNone);
  std::unordered_map<std::uint64_t, std::uint32_t> idx;
  auto bary_pos = [](const Strip& s, std::size_t t, double th, double y) {
    const auto c = s.corners(t);
    const Eigen::Vector3d b = barycentric(c, Eigen::Vector2d(near_to(th, c[0].x()), y));
    const Face& f = s.faces[t];
    return Vec3d(b[0] * s.pos[f[0]] + b[1] * s.pos[f[1]] + b[2] * s.pos[f[2]]);
  };
  auto vertex1 = [&](std::uint32_t a, std::size_t t2) {
    if (id1[a] == kNone) {
      id1[a] = static_cast<std::uint32_t>(hc.v.size());
      HcVertex x{Kind::kH1, a, h1.th[a], h1.y[a], h1.pos[a], Vec3d::Zero()};
      x.v2 = bary_pos(h2, t2, x.th, x.y);
      hc.v.push_back(x);
    }
    return id1[a];
  };
  auto vertex2 = [&](std::uint32_t b, std::size_t t1) {
    if (id2[b] == kNone) {
      id2[b] = static_cast<std::uint32_t>(hc.v.size());
      HcVertex x{Kind::kH2, b, h2.th[b], h2.y[b], Vec3d::Zero(), h2.pos[b]};
      x.v1 = bary_pos(h1, t1, x.th, x.y);
      hc.v.push_back(x);
    }
    return id2[b];
  };
  auto crossing = [&](std::uint32_t e1, std::uint32_t e2) -> std::uint32_t {
    const std::array<std::uint32_t, 2> a = h1.edges[e1], b = h2.edges[e2];
    if (side_of(h1, a[0], a[1], h2, b[0]) == side_of(h1, a[0], a[1], h2, b[1])) return kNone;
    if (side_of(h2, b[0], b[1], h1, a[0]) == side_of(h2, b[0], b[1], h1, a[1])) return kNone;
    const std::uint64_t key = (static_cast<std::uint64_t>(e1) << 32) | e2;
    const auto it = idx.find(key);
    if (it != idx.end()) return it->second;
    const Eigen::Vector2d p(h1.th[a[0]], h1.y[a[0]]), q(h1.th_from(a[0], a[1]), h1.y[a[1]]);
    const Eigen::Vector2d r(near_to(h2.th[b[0]], p.x()), h2.y[b[0]]);
    const Eigen::Vector2d u(r.x() + h2.th_from(b[0], b[1]) - h2.th[b[0]], h2.y[b[1]]);
    const double dp = cross2(r, u, p), dq = cross2(r, u, q);
    const double t = std::clamp(dp / (dp - dq), 0.0, 1.0);
    const double dr = cross2(p, q, r), du = cross2(p, q, u);
    const double t2 = std::clamp(dr / (dr - du), 0.0, 1.0);
    HcVertex x;
    x.kind = Kind::kCross;
    x.th = p.x() + t * (q.x() - p.x());
    x.y = p.y() + t * (q.y() - p.y());
    x.v1 = (1.0 - t) * h1.pos[a[0]] + t * h1.pos[a[1]];
    x.v2 = (1.0 - t2) * h2.pos[b[0]] + t2 * h2.pos[b[1]];
    x.e1 = e1;
    x.e2 = e2;
    x.t1 = t;
    const auto id = static_cast<std::uint32_t>(hc.v.size());
    hc.v.push_back(x);
    idx.emplace(key, id);
    return id;
  };
  (void)g1;
  std::vector<std::pair<double, std::uint32_t>> pts;
  for (std::size_t t1 = 0; t1 < h1.faces.size(); ++t1) {
    const auto c1 = h1.corners(t1);
    const double lo = std::min({c1[0].x(), c1[1].x(), c1[2].x()});
    const double hi = std::max({c1[0].x(), c1[1].x(), c1[2].x()});
    const double ylo = std::min({c1[0].y(), c1[1].y(), c1[2].y()});
    const double yhi = std::max({c1[0].y(), c1[1].y(), c1[2].y()});
    g2.triangles(lo, hi, ylo, yhi, [&](std::uint32_t t2) {
      std::vector<std::uint32_t> ids;
      for (std::uint32_t a : h1.faces[t1]) {
        if (inside(h2, t2, h1, a)) ids.push_back(vertex1(a, t2));
      }
      for (std::uint32_t b : h2.faces[t2]) {
        if (inside(h1, t1, h2, b)) ids.push_back(vertex2(b, t1));
      }
      for (std::uint32_t e1 : h1.face_edges[t1]) {
        for (std::uint32_t e2 : h2.face_edges[t2]) {
          const std::uint32_t x = crossing(e1, e2);
          if (x != kNone) ids.push_back(x);
        }
      }
      if (ids.size() < 3) return;
      Eigen::Vector2d centre = Eigen::Vector2d::Zero();
      std::vector<Eigen::Vector2d> at;
      for (std::uint32_t id : ids) {
        at.emplace_back(near_to(hc.v[id].th, c1[0].x()), hc.v[id].y);
        centre += at.back();
      }
      centre /= static_cast<double>(ids.size());
      pts.clear();
      for (std::size_t k = 0; k < ids.size(); ++k) {
        pts.emplace_back(std::atan2(at[k].y() - centre.y(), at[k].x() - centre.x()), ids[k]);
      }
      triangulate_cell(pts, at, h1.sigma, hc.faces);
    });
  }
  return hc;
}

// The improved variant: H1 below the seam, H2 above it, the two rows of seam crossings merged.
Hc seam_merge(const Strip& h1, const Strip& h2, Grid& g1, Grid& g2) {
  Hc hc;
  struct Part {
    const Strip* s;
    bool lower;
    Kind vk, sk;
    std::vector<std::uint32_t> vid, sid;  // Hc id of a vertex / of an edge's seam point
  };
  Part parts[2] = {{&h1, true, Kind::kH1, Kind::kSeam1, {}, {}},
                   {&h2, false, Kind::kH2, Kind::kSeam2, {}, {}}};
  auto kept = [](const Part& p, std::uint32_t v) { return (p.s->y[v] <= kSeam) == p.lower; };
  // Seam points first (both parts need them to fill their seam edges), sorted by angle.
  std::vector<std::pair<double, std::uint32_t>> seam[2];
  for (int k = 0; k < 2; ++k) {
    Part& p = parts[k];
    const Strip& s = *p.s;
    p.vid.assign(s.global.size(), kNone);
    p.sid.assign(s.edges.size(), kNone);
    for (std::size_t e = 0; e < s.edges.size(); ++e) {
      const auto [u, v] = s.edges[e];
      if (kept(p, u) == kept(p, v)) continue;
      const double t = (kSeam - s.y[u]) / (s.y[v] - s.y[u]);
      HcVertex x;
      x.kind = p.sk;
      x.th = wrap(s.th[u] + t * (s.th_from(u, v) - s.th[u]));
      x.y = kSeam;
      (k == 0 ? x.v1 : x.v2) = (1.0 - t) * s.pos[u] + t * s.pos[v];
      (k == 0 ? x.e1 : x.e2) = static_cast<std::uint32_t>(e);
      x.t1 = t;
      p.sid[e] = static_cast<std::uint32_t>(hc.v.size());
      seam[k].emplace_back(x.th, p.sid[e]);
      hc.v.push_back(x);
    }
    std::sort(seam[k].begin(), seam[k].end());
  }
  // A seam point of H2 close to one of H1's (closer than a quarter of the spacing of either row
  // there) becomes that point: it takes H1's id and gives it its position on F2, so no sliver is
  // made between the two. Each point of H1 takes at most one; the order along the seam stays.
  std::vector<std::pair<double, std::uint32_t>> rest;
  std::vector<std::uint8_t> taken(seam[0].size(), 0);
  const std::size_t n1 = seam[0].size(), n2 = seam[1].size();
  for (std::size_t k = 0; k < n2; ++k) {
    const auto [th, id] = seam[1][k];
    bool merged = false;
    if (n1 >= 2 && n2 >= 2) {
      const auto it = std::lower_bound(seam[0].begin(), seam[0].end(), std::make_pair(th, 0u));
      const std::size_t hi = static_cast<std::size_t>(it - seam[0].begin()) % n1;
      const std::size_t lo = (hi + n1 - 1) % n1;
      const double d_lo = std::abs(wrap(th - seam[0][lo].first));
      const double d_hi = std::abs(wrap(seam[0][hi].first - th));
      const double gap2 = std::min(std::abs(wrap(th - seam[1][(k + n2 - 1) % n2].first)),
                                   std::abs(wrap(seam[1][(k + 1) % n2].first - th)));
      const double tol = 0.25 * std::min(d_lo + d_hi, 2.0 * gap2);
      const std::size_t j = d_lo <= d_hi ? lo : hi;
      if (std::min(d_lo, d_hi) < tol && taken[j] == 0) {
        taken[j] = 1;
        const std::uint32_t to = seam[0][j].second;
        for (std::uint32_t& sid : parts[1].sid) {
          if (sid == id) sid = to;
        }
        hc.v[to].v2 = hc.v[id].v2;
        hc.v[to].both = true;
        hc.v[id].dead = true;
        merged = true;
      }
    }
    if (!merged) rest.emplace_back(th, id);
  }
  seam[1] = std::move(rest);
  // The other part's seam points strictly between angles a and b (a -> b the short way round),
  // in that order.
  auto between = [&](int other, double a, double b) {
    std::vector<std::pair<double, std::uint32_t>> r;
    const double span = wrap(b - a);
    for (const auto& [th, id] : seam[other]) {
      const double d = wrap(th - a);
      if (span > 0.0 ? (d > 0.0 && d < span) : (d < 0.0 && d > span))
        r.emplace_back(std::abs(d), id);
    }
    std::sort(r.begin(), r.end());
    return r;
  };
  for (int k = 0; k < 2; ++k) {
    Part& p = parts[k];
    const Strip& s = *p.s;
    for (std::size_t t = 0; t < s.faces.size(); ++t) {
      const Face& f = s.faces[t];
      std::vector<std::uint32_t> poly;  // Hc ids, in the face's order (Sutherland-Hodgman)
      std::vector<std::uint8_t> on_seam;
      for (std::size_t i = 0; i < 3; ++i) {
        const std::uint32_t u = f[i], v = f[(i + 1) % 3];
        if (kept(p, u)) {
          if (p.vid[u] == kNone) {
            p.vid[u] = static_cast<std::uint32_t>(hc.v.size());
            HcVertex x;
            x.kind = p.vk;
            x.src = u;
            x.th = s.th[u];
            x.y = s.y[u];
            (k == 0 ? x.v1 : x.v2) = s.pos[u];
            hc.v.push_back(x);
          }
          poly.push_back(p.vid[u]);
          on_seam.push_back(0);
        }
        if (kept(p, u) != kept(p, v)) {
          poly.push_back(p.sid[s.face_edges[t][i]]);
          on_seam.push_back(1);
        }
      }
      if (poly.size() < 3) continue;
      // Fill the seam edge (two consecutive seam points) with the other part's seam points.
      std::vector<std::uint32_t> full;
      std::size_t apex = 0;
      for (std::size_t i = 0; i < poly.size(); ++i) {
        full.push_back(poly[i]);
        const std::size_t j = (i + 1) % poly.size();
        if (on_seam[i] != 0 && on_seam[j] != 0) {
          for (const auto& [d, id] : between(1 - k, hc.v[poly[i]].th, hc.v[poly[j]].th)) {
            (void)d;
            full.push_back(id);
          }
        }
      }
      for (std::size_t i = 0; i < full.size(); ++i) {
        const Kind kd = hc.v[full[i]].kind;
        if (kd == Kind::kH1 || kd == Kind::kH2) {
          apex = i;
          break;
        }
      }
      std::rotate(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(apex), full.end());
      for (std::size_t i = 1; i + 1 < full.size(); ++i) {
        hc.faces.push_back({full[0], full[i], full[i + 1]});
      }
    }
  }
  // The other side's position of every Hc vertex.
  for (HcVertex& x : hc.v) {
    const bool on1 = x.kind == Kind::kH1 || x.kind == Kind::kSeam1;
    if (x.dead || x.both) continue;
    if (on1) {
      x.v2 = locate(h2, g2, x.th, x.y);
    } else {
      x.v1 = locate(h1, g1, x.th, x.y);
    }
  }
  return hc;
}

// ---------------------------------------------------------------------------------------------
// Assembly helpers.

// A face whose edges carry extra points (collinear with them): a convex polygon, triangulated by
// clipping ears until a triangle is left.
void triangulate_polygon(std::vector<std::uint32_t> poly, const std::vector<Vec3f>& pos,
                         const Vec3d& normal, std::vector<Face>& out) {
  while (poly.size() > 3) {
    const std::size_t n = poly.size();
    std::vector<double> area(n);
    double largest = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3d a = pos[poly[(i + n - 1) % n]].cast<double>();
      const Vec3d b = pos[poly[i]].cast<double>();
      const Vec3d c = pos[poly[(i + 1) % n]].cast<double>();
      area[i] = (b - a).cross(c - a).dot(normal);
      largest = std::max(largest, area[i]);
    }
    // The smallest ear that is not flat (see triangulate_cell).
    std::size_t best = 0;
    bool found = false;
    for (std::size_t i = 0; i < n; ++i) {
      if (area[i] > 1e-9 * largest && (!found || area[i] < area[best])) {
        best = i;
        found = true;
      }
    }
    out.push_back({poly[(best + n - 1) % n], poly[best], poly[(best + 1) % n]});
    poly.erase(poly.begin() + static_cast<std::ptrdiff_t>(best));
  }
  out.push_back({poly[0], poly[1], poly[2]});
}

// Largest angle between the normals of the two faces across any of the given edges, degrees.
double max_angle_across(const TriMesh& m, const std::unordered_set<std::uint64_t>& edges) {
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> faces;
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    for (std::size_t i = 0; i < 3; ++i) {
      const std::uint64_t k = edge_key(m.faces[f][i], m.faces[f][(i + 1) % 3]);
      if (edges.count(k) != 0) faces[k].push_back(f);
    }
  }
  double worst = 0.0;
  for (const auto& [k, fs] : faces) {
    if (fs.size() != 2) continue;
    const Vec3d a = face_cross(m, fs[0]).normalized(), b = face_cross(m, fs[1]).normalized();
    worst = std::max(worst, std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / std::numbers::pi);
  }
  return worst;
}

std::unordered_set<std::uint64_t> loop_edges(const std::vector<std::uint32_t>& loop,
                                             std::uint32_t offset = 0) {
  std::unordered_set<std::uint64_t> e;
  for (std::size_t i = 0; i < loop.size(); ++i) {
    e.insert(edge_key(loop[i] + offset, loop[(i + 1) % loop.size()] + offset));
  }
  return e;
}

Vec3d vector_area(const TriMesh& m, const std::vector<std::uint32_t>& loop) {
  Vec3d a = Vec3d::Zero();
  for (std::size_t i = 0; i < loop.size(); ++i) {
    a += m.positions[loop[i]].cast<double>().cross(
        m.positions[loop[(i + 1) % loop.size()]].cast<double>());
  }
  return a;
}

// The band for `params`, the first one (of the sizes tried) that is an annulus and maps onto
// the strip without folding.
std::pair<Band, Strip> band_and_map(const TriMesh& mesh, const BoundaryLoop& loop,
                                    const FusionParams& params, const Axis& axis, double y_rim,
                                    double y_loop, const char* what) {
  const Links links = make_links(mesh);
  const std::vector<std::size_t> rings = ring_distance(links, mesh.vertex_count(), loop);
  std::vector<double> ring_d(rings.size());
  for (std::size_t i = 0; i < rings.size(); ++i) ring_d[i] = static_cast<double>(rings[i]);
  std::vector<std::pair<const std::vector<double>*, double>> tries;
  std::vector<double> length_d;
  if (params.band_width > 0.0) {
    length_d = edge_distance(mesh, links, loop);
    for (double f : {1.0, 0.75, 0.5, 0.25}) tries.emplace_back(&length_d, f * params.band_width);
    for (double k : {1.0, 2.0, 3.0}) tries.emplace_back(&ring_d, k);
  } else {
    const auto k = static_cast<double>(params.band_rings);
    for (double r = k; r >= 1.0; r -= 1.0) tries.emplace_back(&ring_d, r);
    for (double r = k + 1.0; r <= k + 3.0; r += 1.0) tries.emplace_back(&ring_d, r);
  }
  for (const auto& [d, limit] : tries) {
    std::optional<Band> band = make_band(mesh, links, loop, *d, limit, rings);
    if (!band) continue;
    std::optional<Strip> strip = map_band(mesh, *band, axis, y_rim, y_loop, what);
    if (strip) return {std::move(*band), std::move(*strip)};
  }
  throw FusionError(std::string("fuse: the ") + what +
                    ": no band next to its loop (of the widths tried) is an annulus that maps "
                    "onto a strip without folding: is the loop's neighbourhood pinched?");
}

// The seam's self-intersections into the report: Fc is the output's last fc_faces faces. Where
// some cross, the seam is repaired locally (untangle.hpp) with `rounds`, the flags following the
// vertices (the refill's own get 0), and what is left is reported.
void check_seam(FusionResult& r, int rounds) {
  const std::size_t nf = r.mesh.face_count();
  std::vector<std::uint32_t> seam;
  for (std::size_t f = nf - std::min(r.report.fc_faces, nf); f < nf; ++f) {
    seam.push_back(static_cast<std::uint32_t>(f));
  }
  const IntersectionReport x = self_intersections(r.mesh, seam);
  r.report.seam_intersections = x.pairs;
  r.report.seam_check_ms = x.ms;
  r.report.untangle.pairs_before = r.report.untangle.pairs_after = x.pairs;
  if (x.pairs == 0 || rounds <= 0) return;
  UntangleParams up;
  up.rounds = rounds;
  up.fill.max_loop_vertices = 8192;
  up.fill.refine = true;
  TriMesh mesh = r.mesh;
  UntangleReport u = untangle(mesh, {}, seam, up);
  if (u.rounds > 0) {
    // Faces keep their order and the refill comes last: the transition is still the last faces.
    std::vector<std::uint8_t> flags(mesh.vertex_count(), 0);
    for (std::size_t v = 0; v < u.vertex_map.size(); ++v) {
      if (u.vertex_map[v] != kNone) flags[u.vertex_map[v]] = r.flags[v];
    }
    const TopologyReport topo = check_topology(mesh);
    if (topo.clean() && topo.boundary_edges == 0 && topo.components == 1) {
      r.mesh = std::move(mesh);
      r.flags = std::move(flags);
      r.report.fc_faces = u.region_faces;
      r.report.output_vertices = r.mesh.vertex_count();
      r.report.output_faces = r.mesh.face_count();
      r.report.seam_intersections = u.pairs_after;
    } else {
      u.pairs_after = x.pairs;  // not kept
    }
  }
  u.vertex_map.clear();
  r.report.untangle = std::move(u);
}

}  // namespace

std::vector<std::size_t> ring_distance(const TriMesh& mesh, const BoundaryLoop& loop) {
  return ring_distance(make_links(mesh), mesh.vertex_count(), loop);
}

const char* to_string(FusionVariant v) {
  return v == FusionVariant::kOriginal ? "original" : "improved";
}

FusionVariant parse_fusion_variant(const std::string& text) {
  if (text == "original") return FusionVariant::kOriginal;
  if (text == "improved") return FusionVariant::kImproved;
  throw FusionError("fuse: fusion variant \"" + text + "\": must be original or improved");
}

double fusion_blend(double s) {
  // de Boor's algorithm on the clamped knots (0, 0, 0, 0, 1/2, 1, 1, 1, 1).
  constexpr std::array<double, 9> knots{0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 1.0};
  constexpr std::array<double, 5> control{0.0, 0.0, 0.5, 1.0, 1.0};
  constexpr std::size_t p = 3;
  s = std::clamp(s, 0.0, 1.0);
  const std::size_t k = s < 0.5 ? 3 : 4;  // knots[k] <= s < knots[k + 1] (s = 1: the last span)
  std::array<double, 4> d{};
  for (std::size_t j = 0; j <= p; ++j) d[j] = control[j + k - p];
  for (std::size_t r = 1; r <= p; ++r) {
    for (std::size_t j = p; j >= r; --j) {
      const std::size_t i = j + k - p;
      const double alpha = (s - knots[i]) / (knots[i + 1 + p - r] - knots[i]);
      d[j] = (1.0 - alpha) * d[j - 1] + alpha * d[j];
    }
  }
  return d[p];
}

FusionResult fuse(const TriMesh& head, const BoundaryLoop& head_loop, const TriMesh& body,
                  const BoundaryLoop& body_loop, const FusionParams& params,
                  std::span<const std::uint8_t> head_flags) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!head_flags.empty() && head_flags.size() != head.vertex_count()) {
    throw FusionError("fuse: " + std::to_string(head_flags.size()) + " head flags for " +
                      std::to_string(head.vertex_count()) + " head vertices");
  }
  if (params.band_width == 0.0 && params.band_rings < 1) {
    throw FusionError("fuse: band_rings = 0: must be at least 1 (or give a band_width)");
  }
  if (!(params.band_width >= 0.0)) throw FusionError("fuse: band_width must be >= 0");
  check_input(head, head_loop, "head");
  check_input(body, body_loop, "body");
  // The head's loop runs one way round seen from outside, the body's hole the other: facing
  // each other, their vector areas (of the head's reversed) point the same way.
  if (-vector_area(head, head_loop.vertices).dot(vector_area(body, body_loop.vertices)) <= 0.0) {
    throw FusionError(
        "fuse: the head's neck loop and the body's neck hole do not face each other (their "
        "rims wind the same way seen from the head): align the head first");
  }
  const LoopShape shape = measure_loop(body, body_loop);
  Axis axis;
  axis.c = shape.centroid;
  axis.e1 = shape.normal.unitOrthogonal();
  axis.e2 = shape.normal.cross(axis.e1);

  std::optional<std::pair<Band, Strip>> side1, side2;
  try {
    side1 = band_and_map(head, head_loop, params, axis, 0.0, 1.0 + kOverlap, "head");
    side2 = band_and_map(body, body_loop, params, axis, 1.0, -kOverlap, "body");
  } catch (const FusionError& e) {
    // No band maps (a neck loop that runs round holes, a pinched rim): the zipper, which needs
    // none.
    FusionResult z = fuse_zipper(head, head_loop, body, body_loop, head_flags);
    z.report.variant = params.variant;
    z.report.fallback += std::string("; because ") + e.what();
    check_seam(z, params.untangle_rounds);
    z.report.fuse_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return z;
  }
  // Plain references, not structured bindings: lambdas below use them, and clang 14 (the fuzz
  // build) does not capture a structured binding.
  Band& band1 = side1->first;
  Strip& h1 = side1->second;
  Band& band2 = side2->first;
  Strip& h2_base = side2->second;
  if (h1.sigma != h2_base.sigma) {
    throw FusionError(
        "fuse: the head's band and the body's band map onto the strip with opposite "
        "orientations (the loops do not face each other): align the head first");
  }
  // H1 and H2 in special position (a vertex of one exactly on an edge of the other, as with two
  // regular meshes of the same symmetry) make cells the overlay cannot tell apart: then H2 is
  // turned by a small fraction of a turn and the merge done again.
  std::string failure;
  auto attempt = [&](const Strip& h2) -> std::optional<FusionResult> {
    Grid g1, g2;
    g1.build(h1);
    g2.build(h2);
    Hc hc = params.variant == FusionVariant::kOriginal ? overlay(h1, h2, g1, g2)
                                                       : seam_merge(h1, h2, g1, g2);

    // Output: the kept head, the kept body, then Fc's own vertices.
    FusionResult result;
    FusionReport& rep = result.report;
    rep.variant = params.variant;
    TriMesh& out = result.mesh;
    out.positions = head.positions;
    const auto offset = static_cast<std::uint32_t>(head.vertex_count());
    out.positions.insert(out.positions.end(), body.positions.begin(), body.positions.end());
    std::vector<std::uint8_t> flags(out.positions.size(), 0);
    if (!head_flags.empty()) std::copy(head_flags.begin(), head_flags.end(), flags.begin());
    std::vector<std::uint32_t> at(hc.v.size(), kNone);
    std::size_t dead = 0;
    for (std::size_t i = 0; i < hc.v.size(); ++i) {
      const HcVertex& x = hc.v[i];
      if (x.dead) {
        ++dead;
        continue;
      }
      if (x.kind == Kind::kH1) {
        ++rep.inherited_f1;
        if (h1.side[x.src] == 2) {
          at[i] = h1.global[x.src];
          continue;
        }
      } else if (x.kind == Kind::kH2) {
        ++rep.inherited_f2;
        if (h2.side[x.src] == 2) {
          at[i] = h2.global[x.src] + offset;
          continue;
        }
      } else {
        ++rep.vertices_added;
      }
      const double f = fusion_blend(1.0 - x.y);  // eq. 6, s = 1 - l / L
      at[i] = static_cast<std::uint32_t>(out.positions.size());
      out.positions.push_back((f * x.v1 + (1.0 - f) * x.v2).cast<float>());
      flags.push_back(x.kind == Kind::kH1 && !head_flags.empty() ? head_flags[h1.global[x.src]]
                                                                 : 0);
    }
    // Crossings on A and B: the kept faces along them get those points on their rim edge.
    std::unordered_map<std::uint64_t, std::vector<std::pair<double, std::uint32_t>>> splits;
    for (std::size_t i = 0; i < hc.v.size(); ++i) {
      const HcVertex& x = hc.v[i];
      if (x.kind != Kind::kCross) continue;
      const auto [a, b] = h1.edges[x.e1];
      if (h1.side[a] == 2 && h1.side[b] == 2) {
        splits[edge_key(h1.global[a], h1.global[b])].emplace_back(
            h1.global[a] < h1.global[b] ? x.t1 : 1.0 - x.t1, at[i]);
      }
      const auto [c, d] = h2.edges[x.e2];
      if (h2.side[c] == 2 && h2.side[d] == 2) {
        // Its parameter along the H2 edge, from the 3D point.
        const Vec3d pc = h2.pos[c], pd = h2.pos[d];
        const double t = std::clamp((x.v2 - pc).dot(pd - pc) / (pd - pc).squaredNorm(), 0.0, 1.0);
        const std::uint32_t gc = h2.global[c] + offset, gd = h2.global[d] + offset;
        splits[edge_key(gc, gd)].emplace_back(gc < gd ? t : 1.0 - t, at[i]);
      }
    }
    for (auto& [k, v] : splits) std::sort(v.begin(), v.end());
    auto add_kept = [&](const std::vector<Face>& faces, std::uint32_t off) {
      for (Face f : faces) {
        for (std::uint32_t& v : f) v += off;
        bool split = false;
        std::vector<std::uint32_t> poly;
        for (std::size_t i = 0; i < 3; ++i) {
          const std::uint32_t u = f[i], v = f[(i + 1) % 3];
          poly.push_back(u);
          const auto it = splits.find(edge_key(u, v));
          if (it == splits.end()) continue;
          split = true;
          if (u < v) {
            for (const auto& pt : it->second) poly.push_back(pt.second);
          } else {
            for (auto r = it->second.rbegin(); r != it->second.rend(); ++r)
              poly.push_back(r->second);
          }
        }
        if (!split) {
          out.faces.push_back(f);
          continue;
        }
        ++rep.rim_faces_split;
        const Vec3d n = (out.positions[f[1]] - out.positions[f[0]])
                            .cast<double>()
                            .cross((out.positions[f[2]] - out.positions[f[0]]).cast<double>());
        triangulate_polygon(poly, out.positions, n, out.faces);
      }
    };
    add_kept(band1.kept, 0);
    add_kept(band2.kept, offset);
    const std::size_t fc_start = out.faces.size();
    for (const Face& f : hc.faces) {
      const Face g{at[f[0]], at[f[1]], at[f[2]]};
      if (g[0] == g[1] || g[1] == g[2] || g[0] == g[2]) continue;
      out.faces.push_back(g);
    }

    // Table 1 and the rest of the report.
    rep.f1_vertices = h1.global.size();
    rep.f1_faces = h1.faces.size();
    rep.f2_vertices = h2.global.size();
    rep.f2_faces = h2.faces.size();
    rep.fc_vertices = hc.v.size() - dead;
    rep.fc_faces = out.faces.size() - fc_start;
    rep.head_rings = band1.rings;
    rep.body_rings = band2.rings;
    {
      std::unordered_set<std::uint64_t> rim_in = loop_edges(band1.rim);
      rep.input_rim_angle_deg = max_angle_across(head, rim_in);
      rep.input_rim_angle_deg =
          std::max(rep.input_rim_angle_deg, max_angle_across(body, loop_edges(band2.rim)));
    }
    const std::vector<std::uint32_t> old_to_new = remove_unreferenced_vertices(out);
    result.flags.assign(out.vertex_count(), 0);
    for (std::size_t v = 0; v < old_to_new.size(); ++v) {
      if (old_to_new[v] != kNone) result.flags[old_to_new[v]] = flags[v];
    }
    {
      // The rims in the output: A and B, and the points split onto them.
      std::vector<std::uint8_t> rim(out.vertex_count(), 0);
      auto mark = [&](std::uint32_t old) {
        if (old_to_new[old] != kNone) rim[old_to_new[old]] = 1;
      };
      for (std::uint32_t v : band1.rim) mark(v);
      for (std::uint32_t v : band2.rim) mark(v + offset);
      for (const auto& [k, v] : splits) {
        for (const auto& pt : v) mark(pt.second);
      }
      std::unordered_set<std::uint64_t> edges;
      for (const Face& f : out.faces) {
        for (std::size_t i = 0; i < 3; ++i) {
          if (rim[f[i]] != 0 && rim[f[(i + 1) % 3]] != 0)
            edges.insert(edge_key(f[i], f[(i + 1) % 3]));
        }
      }
      rep.rim_angle_deg = max_angle_across(out, edges);
    }
    rep.output_vertices = out.vertex_count();
    rep.output_faces = out.face_count();
    rep.vertex_change = static_cast<std::ptrdiff_t>(out.vertex_count()) -
                        static_cast<std::ptrdiff_t>(head.vertex_count() + body.vertex_count());

    const TopologyReport topo = check_topology(out);
    if (!topo.clean() || topo.boundary_edges != 0 || topo.components != 1) {
      failure = std::string("fuse: the fused mesh (") + to_string(params.variant) +
                ") is not closed, clean and in one piece: " + topo.summary();
      return std::nullopt;
    }
    return result;
  };
  std::optional<FusionResult> done;
  for (const double turn : {0.0, 1e-6, 3.1e-5, 7.3e-4}) {
    Strip h2t = h2_base;
    for (double& t : h2t.th) t += kTwoPi * turn;
    done = attempt(h2t);
    if (done) break;
  }
  if (!done) throw FusionError(failure);
  FusionResult result = std::move(*done);
  check_seam(result, params.untangle_rounds);
  FusionReport& rep = result.report;
  rep.fuse_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace booth::core
