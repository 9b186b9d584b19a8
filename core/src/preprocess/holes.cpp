// SPDX-License-Identifier: Apache-2.0
#include "booth/core/holes.hpp"

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <Eigen/SparseCore>
#include <Eigen/SparseLU>
#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "booth/core/intersect.hpp"

namespace booth::core {
namespace {

bool repeats_vertex(const Face& t) {
  return t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
}

std::string describe(const BoundaryLoop& loop) {
  std::string s = "loop of " + std::to_string(loop.vertices.size()) + " vertices";
  if (!loop.vertices.empty()) s += " from vertex " + std::to_string(loop.vertices.front());
  return s;
}

Vec3d pos(const TriMesh& mesh, std::uint32_t v) {
  return mesh.positions[v].cast<double>();
}

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

// The weight of a (partial) triangulation, Liepa's lexicographic pair. The largest dihedral
// angle is kept as the smallest cosine between neighbouring normals (no acos in the inner loop):
// a larger min_cos is better; equal ones fall to the smaller area.
struct Weight {
  double min_cos = 1.0;
  double area = 0.0;
  bool valid = false;
};

bool better(const Weight& a, const Weight& b, bool area_first) {
  if (a.valid != b.valid) return a.valid;
  if (area_first && a.area != b.area) return a.area < b.area;
  if (a.min_cos != b.min_cos) return a.min_cos > b.min_cos;
  return a.area < b.area;
}

// One way of making a patch. fill_holes tries them in turn (ways_for) until a patch crosses
// nothing: Liepa's (the dihedral weight, refined, thin-plate faired), the same faired as a
// membrane (L(v) = 0: the patch spans the rim as tautly as the refinement allows, where the
// thin plate's continued slope can carry it through the surface beside a bent rim), and the
// coarse triangulations over the rim alone, by Liepa's weight and by least area.
struct Way {
  bool refine = true;
  int fair_order = 2;  // 2: L(L(v)) = 0, thin plate; 1: L(v) = 0, membrane
  bool area_first = false;
};

std::uint64_t edge_key(std::size_t a, std::size_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint64_t>(b);
}

// One polygon for the dynamic programme: its points in order; for each side j (point j -> j+1,
// the last side back to point 0) the unit normal of the face across it (zero: no face, or not
// known yet: it constrains nothing); for each point its index in the loop.
struct Polygon {
  std::vector<Vec3d> p;
  std::vector<Vec3d> across;
  std::vector<std::size_t> at;
};

struct Triangulation {
  std::vector<std::array<std::size_t, 3>> faces;  // loop indices (i, k, m), in the mesh's order
  double min_cos = 1.0;
  double area = 0.0;
};

// Barequet-Sharir's programme over one polygon. `taken` holds the loop index pairs already joined
// by a mesh edge (never a diagonal). std::nullopt when no triangulation is left.
std::optional<Triangulation> triangulate(const Polygon& poly,
                                         const std::unordered_set<std::uint64_t>& taken,
                                         double min_double_area, bool area_first) {
  const std::vector<Vec3d>& p = poly.p;
  const std::size_t n = p.size();
  // Sub-polygon i..k (i < k): its best weight, the apex of its triangle on edge (i, k), and that
  // triangle's unit normal (what the enclosing triangle compares its own with).
  std::vector<Weight> w(n * n);
  std::vector<std::uint32_t> apex(n * n, kNone);
  std::vector<Vec3d> normal(n * n, Vec3d::Zero());
  for (std::size_t i = 0; i + 1 < n; ++i) {
    w[i * n + i + 1] = Weight{1.0, 0.0, true};
    normal[i * n + i + 1] = poly.across[i];  // across a polygon side: the face there
  }
  const Vec3d closing_normal = poly.across[n - 1];

  auto is_new_edge_ok = [&](std::size_t a, std::size_t b) {
    const bool side = b == a + 1 || (a == 0 && b == n - 1);
    return side || !taken.contains(edge_key(poly.at[a], poly.at[b]));
  };
  auto cos_to = [](const Vec3d& a, const Vec3d& b) {
    if (b.isZero()) return 1.0;
    return std::clamp(a.dot(b), -1.0, 1.0);
  };

  for (std::size_t len = 2; len < n; ++len) {
    for (std::size_t i = 0; i + len < n; ++i) {
      const std::size_t k = i + len;
      if (!is_new_edge_ok(i, k)) continue;  // stays invalid
      Weight best;
      std::uint32_t best_m = kNone;
      Vec3d best_normal = Vec3d::Zero();
      for (std::size_t m = i + 1; m < k; ++m) {
        const Weight& left = w[i * n + m];
        const Weight& right = w[m * n + k];
        if (!left.valid || !right.valid) continue;
        // The patch face is (i, k, m): it runs k -> m -> i, against the polygon's direction, as
        // the faces across its sides require.
        const Vec3d c = (p[k] - p[i]).cross(p[m] - p[i]);
        const double dbl_area = c.norm();
        if (!(dbl_area > min_double_area)) continue;
        const Vec3d nt = c / dbl_area;
        double worst = std::min(left.min_cos, right.min_cos);
        worst = std::min(worst, cos_to(nt, normal[i * n + m]));
        worst = std::min(worst, cos_to(nt, normal[m * n + k]));
        if (i == 0 && k == n - 1) worst = std::min(worst, cos_to(nt, closing_normal));
        const Weight cand{worst, left.area + right.area + 0.5 * dbl_area, true};
        if (better(cand, best, area_first)) {
          best = cand;
          best_m = static_cast<std::uint32_t>(m);
          best_normal = nt;
        }
      }
      w[i * n + k] = best;
      apex[i * n + k] = best_m;
      normal[i * n + k] = best_normal;
    }
  }
  const Weight& top = w[n - 1];
  if (!top.valid) return std::nullopt;

  Triangulation t;
  t.min_cos = top.min_cos;
  t.area = top.area;
  // Sub-polygon by sub-polygon (explicit stack: no recursion depth limit).
  std::vector<std::pair<std::size_t, std::size_t>> todo{{0, n - 1}};
  while (!todo.empty()) {
    const auto [i, k] = todo.back();
    todo.pop_back();
    if (k - i < 2) continue;
    const std::size_t m = apex[i * n + k];
    t.faces.push_back({poly.at[i], poly.at[k], poly.at[m]});
    todo.emplace_back(i, m);
    todo.emplace_back(m, k);
  }
  return t;
}

// What is known around a loop from the mesh, for the programme and for the refinement.
struct Rim {
  std::vector<std::uint32_t> opposite;             // third vertex of the face on loop edge j
  std::unordered_set<std::uint64_t> taken;         // loop index pairs joined by a mesh edge
  std::vector<double> sigma;                       // mean length of each loop vertex's edges
  std::vector<std::vector<std::uint32_t>> around;  // each loop vertex's mesh neighbours
};

// Every loop's rim in one pass over the faces, before any patch is added (a patch touches only
// its own loop's vertices, so the others' rims stay as read). O(F + sum n).
std::vector<Rim> read_rims(const TriMesh& mesh, std::span<const BoundaryLoop> loops) {
  std::vector<std::uint32_t> loop_of(mesh.positions.size(), kNone);
  std::vector<std::uint32_t> index(mesh.positions.size(), 0);
  std::vector<Rim> rims(loops.size());
  std::vector<std::vector<std::size_t>> count(loops.size());
  for (std::size_t l = 0; l < loops.size(); ++l) {
    const std::size_t n = loops[l].vertices.size();
    for (std::size_t j = 0; j < n; ++j) {
      loop_of[loops[l].vertices[j]] = static_cast<std::uint32_t>(l);
      index[loops[l].vertices[j]] = static_cast<std::uint32_t>(j);
    }
    rims[l].opposite.assign(n, kNone);
    rims[l].sigma.assign(n, 0.0);
    rims[l].around.resize(n);
    count[l].assign(n, 0);
  }
  for (const Face& t : mesh.faces) {
    for (std::size_t c = 0; c < 3; ++c) {
      const std::uint32_t l = loop_of[t[c]];
      if (l == kNone) continue;
      Rim& r = rims[l];
      const std::size_t n = loops[l].vertices.size();
      const std::size_t a = index[t[c]];
      for (const std::size_t o : {std::size_t{1}, std::size_t{2}}) {
        const std::uint32_t u = t[(c + o) % 3];
        r.around[a].push_back(u);
        r.sigma[a] += (pos(mesh, u) - pos(mesh, t[c])).norm();
        ++count[l][a];
      }
      const std::uint32_t next = t[(c + 1) % 3];
      if (loop_of[next] != l) continue;
      const std::size_t b = index[next];
      r.taken.insert(edge_key(a, b));
      if (b == (a + 1) % n) r.opposite[a] = t[(c + 2) % 3];
    }
  }
  for (std::size_t l = 0; l < loops.size(); ++l) {
    Rim& r = rims[l];
    for (std::size_t j = 0; j < r.sigma.size(); ++j) {
      if (count[l][j] > 0) r.sigma[j] /= static_cast<double>(count[l][j]);
      std::sort(r.around[j].begin(), r.around[j].end());
      r.around[j].erase(std::unique(r.around[j].begin(), r.around[j].end()), r.around[j].end());
    }
  }
  return rims;
}

// A patch after Liepa's refinement and fairing: the new vertices' positions and the faces over
// loop indices (< n) and new vertices (n + i).
struct Refined {
  std::vector<Vec3d> added;
  std::vector<std::array<std::size_t, 3>> faces;
};

// Float points, as the mesh's own (the arithmetic is done in double).
using PatchMesh = OpenMesh::TriMesh_ArrayKernelT<>;

Vec3d eig(const PatchMesh::Point& q) {
  return Vec3d(q[0], q[1], q[2]);
}

Vec3d point(const PatchMesh& pm, PatchMesh::VertexHandle v) {
  return eig(pm.point(v));
}

// The coarse patch as a mesh of its own: patch vertex j is loop vertex j. false when a face
// cannot be added (the coarse patch is no manifold disc).
bool build_coarse_patch(const TriMesh& mesh, const std::vector<std::uint32_t>& lv,
                        const Triangulation& coarse, PatchMesh& pm) {
  const std::size_t n = lv.size();
  std::vector<PatchMesh::VertexHandle> vh(n);
  for (std::size_t j = 0; j < n; ++j) {
    const Vec3f& q = mesh.positions[lv[j]];
    vh[j] = pm.add_vertex(PatchMesh::Point(q.x(), q.y(), q.z()));
  }
  for (const auto& f : coarse.faces) {
    if (!pm.add_face(vh[f[0]], vh[f[1]], vh[f[2]]).is_valid()) return false;
  }
  return true;
}

// The angle at `at` between the directions to x and to y.
double corner_angle(const Vec3d& at, const Vec3d& x, const Vec3d& y) {
  const Vec3d u = x - at, v = y - at;
  return std::atan2(u.cross(v).norm(), u.dot(v));
}

// Delaunay-like relaxation: an interior edge is flipped when the angles opposite it add up to
// more than pi, unless the flip would fold the pair, repeat an edge of the patch, or join two
// rim vertices that the mesh already joins (the first n patch vertices are the loop's). Returns
// whether e was flipped.
bool relax(PatchMesh& pm, PatchMesh::EdgeHandle e, const Rim& rim, std::size_t n) {
  if (pm.is_boundary(e) || !pm.is_flip_ok(e)) return false;
  const auto h0 = pm.halfedge_handle(e, 0);
  const auto h1 = pm.halfedge_handle(e, 1);
  const auto va = pm.from_vertex_handle(h0);
  const auto vb = pm.to_vertex_handle(h0);
  const auto vc = pm.to_vertex_handle(pm.next_halfedge_handle(h0));
  const auto vd = pm.to_vertex_handle(pm.next_halfedge_handle(h1));
  if (vc.idx() < static_cast<int>(n) && vd.idx() < static_cast<int>(n) &&
      rim.taken.contains(
          edge_key(static_cast<std::size_t>(vc.idx()), static_cast<std::size_t>(vd.idx())))) {
    return false;
  }
  const Vec3d a = point(pm, va), b = point(pm, vb), c = point(pm, vc), d = point(pm, vd);
  if (corner_angle(c, a, b) + corner_angle(d, a, b) <= std::numbers::pi + 1e-9) return false;
  const Vec3d before = (b - a).cross(c - a) + (a - b).cross(d - b);
  if ((d - a).cross(c - a).dot(before) <= 0.0 || (b - d).cross(c - d).dot(before) <= 0.0) {
    return false;
  }
  pm.flip(e);
  return true;
}

// relax() over every edge, pass after pass, until a pass flips none (at most 32 passes).
void relax_all(PatchMesh& pm, const Rim& rim, std::size_t n) {
  for (int pass = 0; pass < 32; ++pass) {
    bool flipped = false;
    for (const auto e : pm.edges()) flipped = relax(pm, e, rim, n) || flipped;
    if (!flipped) break;
  }
}

// One pass of the refinement over the faces there are at its start: a face whose centroid is
// farther (times alpha) from each of its corners than both the face's mean sigma and the
// corner's own is split at the centroid, the new vertex taking the mean sigma, and the edges
// opposite it relaxed. Stops once the patch has max_vertices. Returns whether a face was split.
bool split_pass(PatchMesh& pm, std::vector<double>& sigma, std::size_t max_vertices, const Rim& rim,
                std::size_t n) {
  const double alpha = std::numbers::sqrt2;
  bool split = false;
  const std::size_t nf = pm.n_faces();
  for (std::size_t fi = 0; fi < nf && pm.n_vertices() < max_vertices; ++fi) {
    const auto fh = pm.face_handle(static_cast<int>(fi));
    std::array<PatchMesh::VertexHandle, 3> v;
    std::size_t c = 0;
    for (const auto u : pm.fv_range(fh)) v[c++] = u;
    const Vec3d centre = (point(pm, v[0]) + point(pm, v[1]) + point(pm, v[2])) / 3.0;
    const double s = (sigma[v[0].idx()] + sigma[v[1].idx()] + sigma[v[2].idx()]) / 3.0;
    bool big = true;
    for (const auto u : v) {
      const double d = alpha * (centre - point(pm, u)).norm();
      big = big && d > s && d > sigma[u.idx()];
    }
    if (!big) continue;
    const Vec3f cf = centre.cast<float>();
    const auto nv = pm.add_vertex(PatchMesh::Point(cf.x(), cf.y(), cf.z()));
    pm.split(fh, nv);
    sigma.push_back(s);
    std::vector<PatchMesh::EdgeHandle> outer;
    for (const auto h : pm.voh_range(nv))
      outer.push_back(pm.edge_handle(pm.next_halfedge_handle(h)));
    for (const auto e : outer) (void)relax(pm, e, rim, n);
    split = true;
  }
  return split;
}

// Liepa's refinement: relaxed, then split and relaxed pass after pass (at most 64) until no
// face is split or the patch has max_vertices.
void refine(PatchMesh& pm, std::vector<double>& sigma, std::size_t max_vertices, const Rim& rim,
            std::size_t n) {
  relax_all(pm, rim, n);
  for (int pass = 0; pass < 64 && pm.n_vertices() < max_vertices; ++pass) {
    if (!split_pass(pm, sigma, max_vertices, rim, n)) break;
    relax_all(pm, rim, n);
  }
}

// Neighbour lists over "nodes": patch vertices by their index; mesh vertices off the loop by
// pm.n_vertices() + their place in `outside`. A rim vertex's neighbours are those in the patch
// and in the mesh.
struct FairingNodes {
  std::vector<std::vector<std::size_t>> nbrs;
  std::vector<Vec3d> outside;
};

FairingNodes fairing_nodes(const TriMesh& mesh, const std::vector<std::uint32_t>& lv,
                           const Rim& rim, const PatchMesh& pm) {
  const std::size_t n = lv.size();
  std::unordered_map<std::uint32_t, std::size_t> local;
  for (std::size_t j = 0; j < n; ++j) local.emplace(lv[j], j);
  const std::size_t np = pm.n_vertices();
  FairingNodes nodes;
  std::vector<Vec3d>& outside = nodes.outside;
  std::unordered_map<std::uint32_t, std::size_t> outside_index;
  auto node_of_mesh_vertex = [&](std::uint32_t g) {
    const auto it = local.find(g);
    if (it != local.end()) return it->second;
    const auto [o, fresh] = outside_index.emplace(g, outside.size());
    if (fresh) outside.push_back(pos(mesh, g));
    return np + o->second;
  };
  std::vector<std::vector<std::size_t>>& nbrs = nodes.nbrs;
  nbrs.resize(np);
  for (std::size_t v = 0; v < np; ++v) {
    for (const auto u : pm.vv_range(pm.vertex_handle(static_cast<int>(v)))) {
      nbrs[v].push_back(static_cast<std::size_t>(u.idx()));
    }
    if (v < n) {
      for (const std::uint32_t g : rim.around[v]) nbrs[v].push_back(node_of_mesh_vertex(g));
      std::sort(nbrs[v].begin(), nbrs[v].end());
      nbrs[v].erase(std::unique(nbrs[v].begin(), nbrs[v].end()), nbrs[v].end());
    }
  }
  return nodes;
}

// A node's position: a patch vertex's, or a mesh vertex's off the loop.
Vec3d known(const PatchMesh& pm, const FairingNodes& nodes, std::size_t node) {
  const std::size_t np = pm.n_vertices();
  return node < np ? point(pm, pm.vertex_handle(static_cast<int>(node))) : nodes.outside[node - np];
}

// L(u) = sum_w x_w / |N(u)| - x_u, added to `row` with weight `k`.
void add_umbrella(const std::vector<std::vector<std::size_t>>& nbrs, std::size_t u, double k,
                  std::unordered_map<std::size_t, double>& row) {
  const double share = k / static_cast<double>(nbrs[u].size());
  for (const std::size_t w : nbrs[u]) row[w] += share;
  row[u] -= k;
}

// The fairing equations, one row per new vertex (patch vertex v: row v - n): the unknowns'
// coefficients, and on the right the known nodes' terms moved over.
struct FairingSystem {
  std::vector<Eigen::Triplet<double>> triplets;
  Eigen::MatrixX3d rhs;
};

FairingSystem fairing_system(const PatchMesh& pm, const FairingNodes& nodes, std::size_t n,
                             int fair_order) {
  const std::size_t np = pm.n_vertices();
  const std::size_t unknowns = np - n;
  const std::vector<std::vector<std::size_t>>& nbrs = nodes.nbrs;
  FairingSystem sys;
  sys.rhs = Eigen::MatrixX3d::Zero(static_cast<Eigen::Index>(unknowns), 3);
  std::unordered_map<std::size_t, double> row;
  for (std::size_t v = n; v < np; ++v) {
    row.clear();
    if (fair_order == 1) {
      add_umbrella(nbrs, v, 1.0, row);
    } else {
      const double share = 1.0 / static_cast<double>(nbrs[v].size());
      for (const std::size_t u : nbrs[v]) add_umbrella(nbrs, u, share, row);
      add_umbrella(nbrs, v, -1.0, row);
    }
    const auto r = static_cast<Eigen::Index>(v - n);
    for (const auto& [node, k] : row) {
      if (node >= n && node < np) {
        sys.triplets.emplace_back(r, static_cast<Eigen::Index>(node - n), k);
      } else {
        sys.rhs.row(r) -= k * known(pm, nodes, node).transpose();
      }
    }
  }
  return sys;
}

// The new vertices' positions: the system's solution, or where the refinement put them when the
// solve fails or is not finite.
std::vector<Vec3d> solve_fairing(const FairingSystem& sys, const PatchMesh& pm, std::size_t n) {
  const std::size_t unknowns = pm.n_vertices() - n;
  Eigen::SparseMatrix<double> a(static_cast<Eigen::Index>(unknowns),
                                static_cast<Eigen::Index>(unknowns));
  a.setFromTriplets(sys.triplets.begin(), sys.triplets.end());
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  lu.compute(a);
  Eigen::MatrixX3d x;
  if (lu.info() == Eigen::Success) x = lu.solve(sys.rhs);
  const bool faired = lu.info() == Eigen::Success && x.allFinite();
  std::vector<Vec3d> added(unknowns);
  for (std::size_t i = 0; i < unknowns; ++i) {
    added[i] = faired ? Vec3d(x.row(static_cast<Eigen::Index>(i)).transpose())
                      : point(pm, pm.vertex_handle(static_cast<int>(n + i)));
  }
  return added;
}

// The patch's faces over its vertex indices (loop indices < n, new vertices n + i).
std::vector<std::array<std::size_t, 3>> patch_faces(const PatchMesh& pm) {
  std::vector<std::array<std::size_t, 3>> faces;
  for (const auto f : pm.faces()) {
    std::array<std::size_t, 3> t{};
    std::size_t c = 0;
    for (const auto u : pm.fv_range(f)) t[c++] = static_cast<std::size_t>(u.idx());
    faces.push_back(t);
  }
  return faces;
}

// Liepa's refinement (section 3.2 of the paper, with alpha = sqrt 2) and fairing (section 4,
// the umbrella operator applied twice: a thin-plate surface whose boundary conditions are the
// rim and the mesh ring around it, so the patch continues the surface's slope instead of
// spanning it flat). std::nullopt when the coarse patch cannot be built as a manifold disc.
std::optional<Refined> refine_and_fair(const TriMesh& mesh, const std::vector<std::uint32_t>& lv,
                                       const Rim& rim, const Triangulation& coarse,
                                       const FillParams& params, int fair_order) {
  const std::size_t n = lv.size();
  PatchMesh pm;
  if (!build_coarse_patch(mesh, lv, coarse, pm)) return std::nullopt;
  std::vector<double> sigma = rim.sigma;
  const std::size_t max_vertices = n + params.max_added_per_rim_vertex * n;
  refine(pm, sigma, max_vertices, rim, n);

  // Fairing: for every new vertex v, L(L(v)) = 0 with the uniform umbrella
  // L(v) = mean of v's neighbours - v. L at a rim vertex takes its neighbours in the patch and in
  // the mesh, so the rim and the mesh ring around it are the boundary values.
  const std::size_t unknowns = pm.n_vertices() - n;
  Refined out;
  if (unknowns > 0) {
    const FairingNodes nodes = fairing_nodes(mesh, lv, rim, pm);
    out.added = solve_fairing(fairing_system(pm, nodes, n, fair_order), pm, n);
  }
  out.faces = patch_faces(pm);
  return out;
}

std::vector<Way> ways_for(const FillParams& params) {
  std::vector<Way> ways;
  if (params.refine) {
    ways.push_back({true, 2, false});
    ways.push_back({true, 1, false});
  }
  ways.push_back({false, 0, false});
  ways.push_back({false, 0, true});
  if (!params.check_intersections) ways.resize(1);
  return ways;
}

struct Filled {
  double min_cos = 1.0;
  double area = 0.0;
  std::size_t faces = 0;
  std::size_t vertices = 0;
};

// Fills one loop; appends its faces (and, refined, its vertices).
Filled fill_one(TriMesh& mesh, const BoundaryLoop& loop, const Rim& rim, const FillParams& params,
                const Way& way) {
  const std::vector<std::uint32_t>& lv = loop.vertices;
  const std::size_t n = lv.size();

  // A 3-loop whose three edges are one face's (a lone triangle): its patch would be that face
  // again, reversed, a duplicate.
  if (n == 3 && rim.opposite[0] == lv[2] && rim.opposite[1] == lv[0] && rim.opposite[2] == lv[1]) {
    throw HoleError("fill_holes: " + describe(loop) +
                    ": its three edges are one face's; the patch would duplicate that face");
  }

  std::vector<Vec3d> p(n);
  for (std::size_t j = 0; j < n; ++j) p[j] = pos(mesh, lv[j]);
  // The unit normal of the mesh face on loop edge j, zero if it has none.
  auto rim_normal = [&](std::size_t j) -> Vec3d {
    if (rim.opposite[j] == kNone) return Vec3d::Zero();
    const Vec3d c = (p[(j + 1) % n] - p[j]).cross(pos(mesh, rim.opposite[j]) - p[j]);
    const double len = c.norm();
    return len > 0.0 ? Vec3d(c / len) : Vec3d::Zero();
  };
  // A new triangle with less area than this, relative to the loop's size, is degenerate.
  double extent = 0.0;
  for (std::size_t j = 0; j < n; ++j) extent = std::max(extent, (p[j] - p[0]).norm());
  const double min_double_area = 1e-12 * extent * extent;
  const std::string none_left =
      "fill_holes: " + describe(loop) +
      ": no triangulation over its vertices keeps the mesh manifold (every choice reuses an "
      "existing edge or makes a zero-area face)";

  Triangulation coarse;
  if (n <= params.dp_vertices) {
    Polygon poly{p, {}, {}};
    for (std::size_t j = 0; j < n; ++j) {
      poly.across.push_back(rim_normal(j));
      poly.at.push_back(j);
    }
    auto t = triangulate(poly, rim.taken, min_double_area, way.area_first);
    if (!t) throw HoleError(none_left);
    coarse = std::move(*t);
  } else {
    // A large loop: one programme over d anchors spaced evenly along it, then one over each
    // stretch of rim between two anchors, closed by their chord (whose far side, the anchors'
    // triangle, is then known). An anchor whose chord the mesh already has moves on by one.
    const std::size_t d = params.dp_vertices;
    std::vector<std::size_t> anchor(d);
    for (std::size_t j = 0; j < d; ++j) anchor[j] = j * n / d;
    // Each chord joins two rim vertices; the mesh must not have that edge already (the rim
    // touches itself there). An anchor is moved within its stretch until its chord is free.
    auto chord_free = [&](std::size_t a, std::size_t b) {
      return (a + 1) % n == b || !rim.taken.contains(edge_key(a, b));
    };
    for (std::size_t j = 1; j < d; ++j) {
      const std::size_t prev = anchor[j - 1];
      const std::size_t limit = j + 1 < d ? anchor[j + 1] : n;  // exclusive
      const std::size_t base = anchor[j];
      bool placed = false;
      for (std::size_t step = 0; step < 2 * (limit - prev) && !placed; ++step) {
        const long off = (step % 2 == 0 ? 1 : -1) * static_cast<long>((step + 1) / 2);
        const long a = static_cast<long>(base) + off;
        if (a <= static_cast<long>(prev) || a >= static_cast<long>(limit)) continue;
        if (chord_free(prev, static_cast<std::size_t>(a))) {
          anchor[j] = static_cast<std::size_t>(a);
          placed = true;
        }
      }
      if (!placed) {
        throw HoleError("fill_holes: " + describe(loop) +
                        ": the rim touches itself (every chord from loop vertex " +
                        std::to_string(prev) + " is an edge already)");
      }
    }
    if (!chord_free(anchor[d - 1], 0)) {
      throw HoleError("fill_holes: " + describe(loop) +
                      ": the rim touches itself (the chord closing the loop is an edge already)");
    }
    Polygon top;
    for (std::size_t j = 0; j < d; ++j) {
      const std::size_t next = j + 1 < d ? anchor[j + 1] : n;
      top.p.push_back(p[anchor[j]]);
      top.across.push_back(next == anchor[j] + 1 ? rim_normal(anchor[j]) : Vec3d::Zero());
      top.at.push_back(anchor[j]);
    }
    auto t = triangulate(top, rim.taken, min_double_area, way.area_first);
    if (!t) throw HoleError(none_left);
    coarse = std::move(*t);
    const std::size_t anchor_faces = coarse.faces.size();
    for (std::size_t j = 0; j < d; ++j) {
      const std::size_t from = anchor[j];
      const std::size_t to = j + 1 < d ? anchor[j + 1] : n;
      if (to == from + 1) continue;
      Polygon stretch;
      for (std::size_t i = from; i <= to; ++i) {
        stretch.p.push_back(p[i % n]);
        stretch.at.push_back(i % n);
        stretch.across.push_back(i < to ? rim_normal(i % n) : Vec3d::Zero());
      }
      // The closing side (to -> from) has the anchors' face across it, the one that runs from
      // `to` to `from` (against the loop, as every patch face on a side does).
      for (std::size_t f = 0; f < anchor_faces; ++f) {
        const auto& af = coarse.faces[f];
        for (std::size_t e = 0; e < 3; ++e) {
          if (af[e] == to % n && af[(e + 1) % 3] == from) {
            stretch.across.back() = (p[af[1]] - p[af[0]]).cross(p[af[2]] - p[af[0]]).normalized();
          }
        }
      }
      auto s = triangulate(stretch, rim.taken, min_double_area, way.area_first);
      if (!s) throw HoleError(none_left);
      coarse.min_cos = std::min(coarse.min_cos, s->min_cos);
      coarse.area += s->area;
      coarse.faces.insert(coarse.faces.end(), s->faces.begin(), s->faces.end());
    }
  }

  Filled r;
  r.min_cos = coarse.min_cos;
  r.area = coarse.area;
  std::optional<Refined> refined;
  if (way.refine) {
    refined = refine_and_fair(mesh, lv, rim, coarse, params, way.fair_order);
  }
  if (refined) {
    const std::size_t base = mesh.positions.size();
    for (const Vec3d& q : refined->added) mesh.positions.push_back(q.cast<float>());
    auto global = [&](std::size_t i) {
      return static_cast<std::uint32_t>(i < n ? lv[i] : base + (i - n));
    };
    for (const auto& f : refined->faces) {
      mesh.faces.push_back({global(f[0]), global(f[1]), global(f[2])});
    }
    r.faces = refined->faces.size();
    r.vertices = refined->added.size();
    r.area = 0.0;
    for (std::size_t f = mesh.faces.size() - r.faces; f < mesh.faces.size(); ++f) {
      r.area += 0.5 * face_cross(mesh, f).norm();
    }
  } else {
    for (const auto& f : coarse.faces) mesh.faces.push_back({lv[f[0]], lv[f[1]], lv[f[2]]});
    r.faces = coarse.faces.size();
  }
  return r;
}

}  // namespace

std::vector<BoundaryLoop> boundary_loops(const TriMesh& mesh) {
  // Each vertex's outgoing halfedges in a compressed table (counting sort, O(F)); an edge a -> b is
  // on the boundary when b has no halfedge back to a. The lists are as short as the valence, so
  // every lookup is a scan of a few entries: no global sort, no hashing.
  const std::size_t nv = mesh.positions.size();
  std::vector<std::size_t> start(nv + 1, 0);
  for (const Face& t : mesh.faces) {
    if (repeats_vertex(t)) continue;
    for (const std::uint32_t v : t) ++start[v + 1];
  }
  for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<std::uint32_t> to(start[nv]);
  {
    std::vector<std::size_t> next(start.begin(), start.end() - 1);
    for (const Face& t : mesh.faces) {
      if (repeats_vertex(t)) continue;
      for (std::size_t c = 0; c < 3; ++c) to[next[t[c]]++] = t[(c + 1) % 3];
    }
  }
  auto has = [&](std::uint32_t a, std::uint32_t b) {
    return std::find(to.begin() + static_cast<long>(start[a]),
                     to.begin() + static_cast<long>(start[a + 1]),
                     b) != to.begin() + static_cast<long>(start[a + 1]);
  };
  std::vector<std::uint32_t> rim_next(nv, kNone);
  for (std::uint32_t a = 0; a < nv; ++a) {
    for (std::size_t i = start[a]; i < start[a + 1]; ++i) {
      const std::uint32_t b = to[i];
      for (std::size_t j = start[a]; j < i; ++j) {
        if (to[j] == b) {
          throw std::invalid_argument("the mesh's boundary: edge " + std::to_string(a) + " -> " +
                                      std::to_string(b) +
                                      " is used by two faces in the same direction (a "
                                      "non-manifold or inconsistently oriented edge; "
                                      "`booth clean` repairs it)");
        }
      }
      if (has(b, a)) continue;
      if (rim_next[a] != kNone) {
        throw std::invalid_argument("the mesh's boundary: vertex " + std::to_string(a) +
                                    " starts two boundary edges (a pinch: a non-manifold vertex; "
                                    "`booth clean` splits it)");
      }
      rim_next[a] = b;
    }
  }
  std::vector<bool> used(nv, false);
  std::vector<BoundaryLoop> loops;
  for (std::uint32_t s = 0; s < nv; ++s) {
    if (rim_next[s] == kNone || used[s]) continue;
    BoundaryLoop loop;
    // On a manifold rim each vertex starts one rim edge and ends one, so the walk comes back to s.
    for (std::uint32_t v = s; v != kNone && !used[v]; v = rim_next[v]) {
      used[v] = true;
      loop.vertices.push_back(v);
    }
    loops.push_back(std::move(loop));
  }
  return loops;
}

LoopShape measure_loop(const TriMesh& mesh, const BoundaryLoop& loop) {
  LoopShape s;
  const std::size_t n = loop.vertices.size();
  s.vertices = n;
  if (n == 0) return s;
  Vec3d weighted = Vec3d::Zero();
  for (std::size_t j = 0; j < n; ++j) {
    const Vec3d a = pos(mesh, loop.vertices[j]);
    const Vec3d b = pos(mesh, loop.vertices[(j + 1) % n]);
    const double len = (b - a).norm();
    s.perimeter += len;
    weighted += 0.5 * len * (a + b);
  }
  s.centroid = s.perimeter > 0.0 ? Vec3d(weighted / s.perimeter) : pos(mesh, loop.vertices[0]);
  // Vector area about the centroid (any origin gives the same for a closed polygon; the centroid
  // keeps the sums small).
  Vec3d area = Vec3d::Zero();
  for (std::size_t j = 0; j < n; ++j) {
    const Vec3d a = pos(mesh, loop.vertices[j]) - s.centroid;
    const Vec3d b = pos(mesh, loop.vertices[(j + 1) % n]) - s.centroid;
    area += 0.5 * a.cross(b);
  }
  s.area = area.norm();
  if (s.area > 0.0) s.normal = -area / s.area;
  s.radius = std::sqrt(s.area / std::numbers::pi);
  return s;
}

FillReport fill_holes(TriMesh& mesh, std::span<const BoundaryLoop> loops,
                      const FillParams& params) {
  if (params.max_loop_vertices < 3) {
    throw std::invalid_argument("fill_holes: max_loop_vertices = " +
                                std::to_string(params.max_loop_vertices) + ": must be at least 3");
  }
  for (const BoundaryLoop& loop : loops) {
    if (loop.vertices.size() < 3) {
      throw HoleError("fill_holes: " + describe(loop) + ": a loop needs at least 3 vertices");
    }
    if (loop.vertices.size() > params.max_loop_vertices) {
      throw HoleError("fill_holes: " + describe(loop) + ": larger than the cap of " +
                      std::to_string(params.max_loop_vertices) +
                      " vertices (max_loop_vertices): not a small hole; the O(n^3) filling is "
                      "refused");
    }
  }
  if (params.dp_vertices < 3) {
    throw std::invalid_argument("fill_holes: dp_vertices = " + std::to_string(params.dp_vertices) +
                                ": must be at least 3");
  }
  FillReport r;
  double worst_cos = 1.0;
  const std::size_t faces_before = mesh.faces.size();
  const std::size_t vertices_before = mesh.positions.size();
  try {
    const std::vector<Rim> rims = read_rims(mesh, loops);
    const std::vector<Way> ways = ways_for(params);
    for (std::size_t l = 0; l < loops.size(); ++l) {
      const BoundaryLoop& loop = loops[l];
      const std::size_t faces0 = mesh.faces.size();
      const std::size_t vertices0 = mesh.positions.size();
      // Each way in turn until its patch crosses nothing (or, unchecked, the first); of patches
      // that all cross, the first that crosses least is kept and its pairs reported.
      std::optional<Filled> kept;
      std::size_t kept_way = 0;
      std::size_t kept_pairs = 0;
      std::exception_ptr first_error;
      for (std::size_t w = 0; w < ways.size(); ++w) {
        Filled f;
        try {
          f = fill_one(mesh, loop, rims[l], params, ways[w]);
        } catch (const HoleError&) {
          if (!first_error) first_error = std::current_exception();
          continue;
        }
        std::size_t pairs = 0;
        if (params.check_intersections) {
          std::vector<std::uint32_t> patch(mesh.faces.size() - faces0);
          for (std::size_t i = 0; i < patch.size(); ++i) {
            patch[i] = static_cast<std::uint32_t>(faces0 + i);
          }
          pairs = self_intersections(mesh, patch).pairs;
        }
        if (!kept || pairs < kept_pairs) {
          kept = f;
          kept_way = w;
          kept_pairs = pairs;
        }
        if (pairs == 0) break;
        mesh.faces.resize(faces0);
        mesh.positions.resize(vertices0);
      }
      if (!kept) std::rethrow_exception(first_error);
      if (kept_pairs > 0) {
        // Every way crossed: the least crossing one, made again (fill_one is deterministic).
        mesh.faces.resize(faces0);
        mesh.positions.resize(vertices0);
        (void)fill_one(mesh, loop, rims[l], params, ways[kept_way]);
        r.intersections += kept_pairs;
        ++r.patches_crossing;
        for (const std::uint32_t v : loop.vertices) r.crossing_rims.push_back(mesh.positions[v]);
      }
      if (kept_way > 0) ++r.patches_remade;
      const Filled& f = *kept;
      worst_cos = std::min(worst_cos, f.min_cos);
      r.area_added += f.area;
      r.faces_added += f.faces;
      r.vertices_added += f.vertices;
      r.largest_loop = std::max(r.largest_loop, loop.vertices.size());
      ++r.loops_filled;
    }
  } catch (...) {
    // All or nothing: only faces and vertices were appended.
    mesh.faces.resize(faces_before);
    mesh.positions.resize(vertices_before);
    throw;
  }
  r.max_dihedral_deg = std::acos(std::clamp(worst_cos, -1.0, 1.0)) * 180.0 / std::numbers::pi;
  return r;
}

FillReport fill_all_holes(TriMesh& mesh, const FillParams& params) {
  const std::vector<BoundaryLoop> loops = boundary_loops(mesh);
  return fill_holes(mesh, loops, params);
}

}  // namespace booth::core
