#include "booth/core/holes.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <unordered_map>
#include <utility>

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

// The weight of a (partial) triangulation, Liepa's lexicographic pair. The largest dihedral
// angle is kept as the smallest cosine between neighbouring normals (no acos in the inner loop):
// a larger min_cos is better; equal ones fall to the smaller area.
struct Weight {
  double min_cos = 1.0;
  double area = 0.0;
  bool valid = false;
};

bool better(const Weight& a, const Weight& b) {
  if (a.valid != b.valid) return a.valid;
  if (a.min_cos != b.min_cos) return a.min_cos > b.min_cos;
  return a.area < b.area;
}

// Triangulates one loop; appends its faces. Returns (worst dihedral cosine, area).
std::pair<double, double> fill_one(TriMesh& mesh, const BoundaryLoop& loop) {
  const std::vector<std::uint32_t>& lv = loop.vertices;
  const std::size_t n = lv.size();

  // Local numbering of the loop's vertices; for each loop edge j (lv[j] -> lv[j+1]) the third
  // vertex of its face; which pairs of loop vertices are already joined by an edge.
  std::unordered_map<std::uint32_t, std::size_t> local;
  local.reserve(2 * n);
  for (std::size_t j = 0; j < n; ++j) local.emplace(lv[j], j);
  constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> opposite(n, kNone);
  std::vector<std::uint8_t> joined(n * n, 0);
  for (const Face& t : mesh.faces) {
    for (std::size_t c = 0; c < 3; ++c) {
      const auto a = local.find(t[c]);
      if (a == local.end()) continue;
      const auto b = local.find(t[(c + 1) % 3]);
      if (b == local.end()) continue;
      joined[a->second * n + b->second] = joined[b->second * n + a->second] = 1;
      if (b->second == (a->second + 1) % n) opposite[a->second] = t[(c + 2) % 3];
    }
  }

  // A 3-loop whose three edges are one face's (a lone triangle): its patch would be that face
  // again, reversed, a duplicate.
  if (n == 3 && opposite[0] == lv[2] && opposite[1] == lv[0] && opposite[2] == lv[1]) {
    throw HoleError("fill_holes: " + describe(loop) +
                    ": its three edges are one face's; the patch would duplicate that face");
  }

  std::vector<Vec3d> p(n);
  for (std::size_t j = 0; j < n; ++j) p[j] = pos(mesh, lv[j]);
  // The unit normal of the mesh face on loop edge j, zero if it has none.
  auto rim_normal = [&](std::size_t j) -> Vec3d {
    if (opposite[j] == kNone) return Vec3d::Zero();
    const Vec3d c = (p[(j + 1) % n] - p[j]).cross(pos(mesh, opposite[j]) - p[j]);
    const double len = c.norm();
    return len > 0.0 ? Vec3d(c / len) : Vec3d::Zero();
  };
  // A new triangle with less area than this, relative to the loop's size, is degenerate.
  double extent = 0.0;
  for (std::size_t j = 0; j < n; ++j) extent = std::max(extent, (p[j] - p[0]).norm());
  const double min_double_area = 1e-12 * extent * extent;

  // Sub-polygon i..k (i < k): its best weight, the apex of its triangle on edge (i, k), and that
  // triangle's unit normal (what the enclosing triangle compares its own with).
  std::vector<Weight> w(n * n);
  std::vector<std::uint32_t> apex(n * n, kNone);
  std::vector<Vec3d> normal(n * n, Vec3d::Zero());
  for (std::size_t i = 0; i + 1 < n; ++i) {
    w[i * n + i + 1] = Weight{1.0, 0.0, true};
    normal[i * n + i + 1] = rim_normal(i);  // across a loop edge: the mesh face
  }
  const Vec3d closing_normal = rim_normal(n - 1);  // the face on edge lv[n-1] -> lv[0]

  auto is_new_edge_ok = [&](std::size_t a, std::size_t b) {
    const bool loop_edge = b == a + 1 || (a == 0 && b == n - 1);
    return loop_edge || joined[a * n + b] == 0;
  };
  auto cos_to = [](const Vec3d& a, const Vec3d& b) {
    // A side without a neighbour (zero normal) constrains nothing.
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
        // The patch face is (i, k, m): it runs k -> m -> i, against the loop's direction, as the
        // faces across the loop edges require.
        const Vec3d c = (p[k] - p[i]).cross(p[m] - p[i]);
        const double dbl_area = c.norm();
        if (!(dbl_area > min_double_area)) continue;
        const Vec3d nt = c / dbl_area;
        double worst = std::min(left.min_cos, right.min_cos);
        worst = std::min(worst, cos_to(nt, normal[i * n + m]));
        worst = std::min(worst, cos_to(nt, normal[m * n + k]));
        if (i == 0 && k == n - 1) worst = std::min(worst, cos_to(nt, closing_normal));
        const Weight cand{worst, left.area + right.area + 0.5 * dbl_area, true};
        if (better(cand, best)) {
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
  if (!top.valid) {
    throw HoleError("fill_holes: " + describe(loop) +
                    ": no triangulation over its vertices keeps the mesh manifold (every choice "
                    "reuses an existing edge or makes a zero-area face)");
  }

  // Emit the faces, sub-polygon by sub-polygon (explicit stack: no recursion depth limit).
  std::vector<std::pair<std::size_t, std::size_t>> todo{{0, n - 1}};
  while (!todo.empty()) {
    const auto [i, k] = todo.back();
    todo.pop_back();
    if (k - i < 2) continue;
    const std::size_t m = apex[i * n + k];
    mesh.faces.push_back({lv[i], lv[k], lv[m]});
    todo.emplace_back(i, m);
    todo.emplace_back(m, k);
  }
  return {top.min_cos, top.area};
}

}  // namespace

std::vector<BoundaryLoop> boundary_loops(const TriMesh& mesh) {
  // Each vertex's outgoing halfedges in a compressed table (counting sort, O(F)); an edge a -> b is
  // on the boundary when b has no halfedge back to a. The lists are as short as the valence, so
  // every lookup is a scan of a few entries: no global sort, no hashing.
  constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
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
          throw std::invalid_argument("boundary_loops: edge " + std::to_string(a) + " -> " +
                                      std::to_string(b) +
                                      " is used by two faces in the same direction (a "
                                      "non-manifold or inconsistently oriented edge)");
        }
      }
      if (has(b, a)) continue;
      if (rim_next[a] != kNone) {
        throw std::invalid_argument("boundary_loops: vertex " + std::to_string(a) +
                                    " starts two boundary edges (a pinch: a non-manifold vertex; "
                                    "repair() splits it)");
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
  FillReport r;
  double worst_cos = 1.0;
  const std::size_t faces_before = mesh.faces.size();
  try {
    for (const BoundaryLoop& loop : loops) {
      const auto [min_cos, area] = fill_one(mesh, loop);
      worst_cos = std::min(worst_cos, min_cos);
      r.area_added += area;
      r.faces_added += loop.vertices.size() - 2;
      r.largest_loop = std::max(r.largest_loop, loop.vertices.size());
      ++r.loops_filled;
    }
  } catch (...) {
    mesh.faces.resize(faces_before);  // all or nothing: only faces were appended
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
