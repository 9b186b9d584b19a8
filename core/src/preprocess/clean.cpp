// SPDX-License-Identifier: Apache-2.0
#include "booth/core/clean.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string>

namespace booth::core {
namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

std::string show(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

[[noreturn]] void bad_param(const char* op, const char* name, double value,
                            const std::string& reason) {
  throw std::invalid_argument(std::string(op) + ": " + name + " = " + show(value) + ": " + reason);
}

// Faces are indices into positions; every stage below indexes arrays with them unchecked, so an
// out-of-range index is rejected once, up front (read_mesh guarantees it, hand-built meshes may
// not).
void check_indices(const TriMesh& mesh, const char* op) {
  const std::size_t n = mesh.positions.size();
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (std::uint32_t v : mesh.faces[f]) {
      if (v >= n) {
        throw std::invalid_argument(std::string(op) + ": face " + std::to_string(f) +
                                    " references vertex " + std::to_string(v) +
                                    ", but the mesh has " + std::to_string(n) + " vertices");
      }
    }
  }
}

void validate(const FragmentParams& p) {
  if (!(p.keep_share >= 0.0 && p.keep_share <= 1.0)) {
    bad_param("remove_fragments", "keep_share", p.keep_share, "must be in [0, 1]");
  }
}

void validate(const SmoothParams& p) {
  if (p.iterations < 0) {
    bad_param("smooth", "iterations", p.iterations, "must be at least 0");
  }
  if (!(p.lambda > 0.0 && p.lambda <= 1.0)) {
    bad_param("smooth", "lambda", p.lambda, "must be in (0, 1]");
  }
  if (!(p.sigma >= 0.0 && std::isfinite(p.sigma))) {
    bad_param("smooth", "sigma", p.sigma, "must be finite and at least 0 (0: mean edge length)");
  }
  if (p.taubin && !(p.mu < -p.lambda && std::isfinite(p.mu))) {
    bad_param("smooth", "mu", p.mu,
              "must be finite and below -lambda = " + show(-p.lambda) + " for Taubin smoothing");
  }
}

// Compressed rows: row i is items[offsets[i] .. offsets[i + 1]).
struct Csr {
  std::vector<std::uint32_t> offsets;
  std::vector<std::uint32_t> items;
};

// For each vertex, the faces that use it, in file order. O(V + F).
Csr vertex_faces(const TriMesh& mesh) {
  Csr csr;
  csr.offsets.assign(mesh.positions.size() + 1, 0);
  for (const Face& t : mesh.faces) {
    for (std::uint32_t v : t) {
      ++csr.offsets[v + 1];
    }
  }
  std::partial_sum(csr.offsets.begin(), csr.offsets.end(), csr.offsets.begin());
  csr.items.resize(csr.offsets.back());
  std::vector<std::uint32_t> cursor(csr.offsets.begin(), csr.offsets.end() - 1);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (std::uint32_t v : mesh.faces[f]) {
      csr.items[cursor[v]++] = static_cast<std::uint32_t>(f);
    }
  }
  return csr;
}

// Undirected edges, numbered without a comparison sort: corners are bucketed by the edge's smaller
// vertex (a counting sort, stable in file order), then, within a bucket, the larger vertex is
// matched through a stamp array. O(V + F) with no per-vertex containers.
struct EdgeIndex {
  std::vector<std::uint32_t> edge_of;  // per corner 3 f + k: the edge from corner k to k + 1
  std::vector<std::array<std::uint32_t, 2>> ends;  // per edge: its vertices, smaller first
};

EdgeIndex index_edges(const TriMesh& mesh) {
  const std::size_t n = mesh.positions.size();
  const std::size_t corners = 3 * mesh.faces.size();
  auto ends_of = [&mesh](std::size_t c) {
    const Face& t = mesh.faces[c / 3];
    const std::uint32_t u = t[c % 3], w = t[(c + 1) % 3];
    return std::array<std::uint32_t, 2>{std::min(u, w), std::max(u, w)};
  };
  std::vector<std::uint32_t> offsets(n + 1, 0);
  for (std::size_t c = 0; c < corners; ++c) {
    ++offsets[ends_of(c)[0] + 1];
  }
  std::partial_sum(offsets.begin(), offsets.end(), offsets.begin());
  std::vector<std::uint32_t> bucket(corners);
  {
    std::vector<std::uint32_t> cursor(offsets.begin(), offsets.end() - 1);
    for (std::size_t c = 0; c < corners; ++c) {
      bucket[cursor[ends_of(c)[0]]++] = static_cast<std::uint32_t>(c);
    }
  }
  EdgeIndex index;
  index.edge_of.resize(corners);
  index.ends.reserve(corners / 2 + 1);
  std::vector<std::uint32_t> stamp(n, kNone);  // stamp[b] == a: edge (a, b) already numbered
  std::vector<std::uint32_t> slot(n);
  for (std::uint32_t a = 0; a < n; ++a) {
    for (std::uint32_t i = offsets[a]; i < offsets[a + 1]; ++i) {
      const std::uint32_t c = bucket[i];
      const std::uint32_t b = ends_of(c)[1];
      if (stamp[b] != a) {
        stamp[b] = a;
        slot[b] = static_cast<std::uint32_t>(index.ends.size());
        index.ends.push_back({a, b});
      }
      index.edge_of[c] = slot[b];
    }
  }
  return index;
}

std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];  // path halving keeps the trees flat without recursion
    x = parent[x];
  }
  return x;
}

void unite(std::vector<std::uint32_t>& parent, std::uint32_t a, std::uint32_t b) {
  a = find_root(parent, a);
  b = find_root(parent, b);
  if (a != b) {
    parent[std::max(a, b)] = std::min(a, b);
  }
}

std::uint32_t corner_of(const Face& t, std::uint32_t v) {
  return t[0] == v ? 0u : (t[1] == v ? 1u : 2u);
}

}  // namespace

FragmentReport remove_fragments(TriMesh& mesh, const FragmentParams& params) {
  validate(params);
  check_indices(mesh, "remove_fragments");
  FragmentReport report;
  const std::size_t face_count = mesh.faces.size();
  const std::size_t vertex_count = mesh.positions.size();

  // Depth-first search over faces; two faces are adjacent when they share a vertex. The stack is
  // a heap vector, so a long thin strip cannot overflow the call stack. Each vertex's face list is
  // walked once (seen_vertex), which keeps the search O(V + F) even around high-valence vertices.
  const Csr vf = vertex_faces(mesh);
  std::vector<std::uint32_t> component(face_count, kNone);
  std::vector<std::uint8_t> seen_vertex(vertex_count, 0);
  std::vector<std::size_t> sizes;
  std::vector<std::uint32_t> stack;
  for (std::size_t seed = 0; seed < face_count; ++seed) {
    if (component[seed] != kNone) {
      continue;
    }
    const auto id = static_cast<std::uint32_t>(sizes.size());
    sizes.push_back(0);
    component[seed] = id;
    stack.push_back(static_cast<std::uint32_t>(seed));
    while (!stack.empty()) {
      const std::uint32_t f = stack.back();
      stack.pop_back();
      ++sizes[id];
      for (std::uint32_t v : mesh.faces[f]) {
        if (seen_vertex[v]) {
          continue;
        }
        seen_vertex[v] = 1;
        for (std::uint32_t i = vf.offsets[v]; i < vf.offsets[v + 1]; ++i) {
          const std::uint32_t g = vf.items[i];
          if (component[g] != kNone) {
            continue;
          }
          component[g] = id;
          stack.push_back(g);
        }
      }
    }
  }
  report.components_found = sizes.size();

  // The largest is always kept (the first found on a tie, so the result is deterministic); with a
  // share, so is every component at or above it.
  std::vector<std::uint8_t> keep(sizes.size(), 0);
  if (!sizes.empty()) {
    const auto largest = static_cast<std::size_t>(
        std::distance(sizes.begin(), std::max_element(sizes.begin(), sizes.end())));
    keep[largest] = 1;
    if (params.keep_share > 0.0) {
      const double threshold = params.keep_share * static_cast<double>(face_count);
      for (std::size_t c = 0; c < sizes.size(); ++c) {
        if (static_cast<double>(sizes[c]) >= threshold) {
          keep[c] = 1;
        }
      }
    }
  }
  for (std::size_t c = 0; c < sizes.size(); ++c) {
    if (!keep[c]) {
      ++report.components_removed;
    }
  }

  if (report.components_removed > 0) {
    std::size_t out = 0;
    for (std::size_t f = 0; f < face_count; ++f) {
      if (keep[component[f]]) {
        mesh.faces[out++] = mesh.faces[f];
      }
    }
    report.faces_removed = face_count - out;
    mesh.faces.resize(out);
  }
  remove_unreferenced_vertices(mesh);
  report.vertices_removed = vertex_count - mesh.positions.size();
  return report;
}

RepairReport repair(TriMesh& mesh) {
  check_indices(mesh, "repair");
  RepairReport report;
  const std::size_t face_count = mesh.faces.size();
  std::vector<std::uint8_t> keep(face_count, 1);

  // Degenerate: a repeated index, or a cross product that is exactly zero (collinear or
  // coincident corners). Near-zero slivers are left to the simplifier, which can collapse them.
  for (std::size_t f = 0; f < face_count; ++f) {
    const Face& t = mesh.faces[f];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] ||
        (face_cross(mesh, f).array() == 0.0).all()) {
      keep[f] = 0;
      ++report.degenerate_faces_removed;
    }
  }

  // Duplicates: sort the surviving faces by their sorted vertex triple, file order within a
  // triple, and keep the first of each run. O(F log F).
  {
    struct Keyed {
      Face sorted;
      std::uint32_t face;
    };
    std::vector<Keyed> keyed;
    keyed.reserve(face_count);
    for (std::size_t f = 0; f < face_count; ++f) {
      if (!keep[f]) {
        continue;
      }
      Face s = mesh.faces[f];
      std::sort(s.begin(), s.end());
      keyed.push_back({s, static_cast<std::uint32_t>(f)});
    }
    std::sort(keyed.begin(), keyed.end(), [](const Keyed& a, const Keyed& b) {
      return a.sorted != b.sorted ? a.sorted < b.sorted : a.face < b.face;
    });
    for (std::size_t i = 1; i < keyed.size(); ++i) {
      if (keyed[i].sorted == keyed[i - 1].sorted) {
        keep[keyed[i].face] = 0;
        ++report.duplicate_faces_removed;
      }
    }
  }

  // Non-manifold edges: walk the faces in file order and drop a face when any of its edges already
  // carries two kept faces. A dropped face does not count on its other edges, so exactly the first
  // two faces of every edge survive.
  const EdgeIndex edges = index_edges(mesh);
  std::vector<std::uint8_t> carried(edges.ends.size(), 0);
  std::vector<std::uint32_t> carriers(2 * edges.ends.size(), kNone);  // the kept faces per edge
  for (std::size_t f = 0; f < face_count; ++f) {
    if (!keep[f]) {
      continue;
    }
    const std::uint32_t* e = &edges.edge_of[3 * f];
    if (carried[e[0]] >= 2 || carried[e[1]] >= 2 || carried[e[2]] >= 2) {
      keep[f] = 0;
      ++report.non_manifold_faces_removed;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      carriers[2 * e[k] + carried[e[k]]++] = static_cast<std::uint32_t>(f);
    }
  }

  std::vector<std::uint32_t> new_face(face_count, kNone);
  std::uint32_t kept = 0;
  for (std::size_t f = 0; f < face_count; ++f) {
    if (!keep[f]) {
      continue;
    }
    new_face[f] = kept;
    mesh.faces[kept++] = mesh.faces[f];
  }
  mesh.faces.resize(kept);

  // Non-manifold vertices: the corners at a vertex fall into fans, two corners joining when their
  // faces share an edge at that vertex. Union-find over all 3F corners, fed by every edge that
  // now has exactly two faces. The fan met first in file order keeps the vertex; each further fan
  // gets a copy appended to positions, in order of first appearance. Near O(F).
  std::vector<std::uint32_t> parent(3 * std::size_t{kept});
  std::iota(parent.begin(), parent.end(), 0u);
  for (std::size_t e = 0; e < edges.ends.size(); ++e) {
    if (carried[e] != 2) {
      continue;
    }
    const std::uint32_t f0 = new_face[carriers[2 * e]], f1 = new_face[carriers[2 * e + 1]];
    for (std::uint32_t v : edges.ends[e]) {
      unite(parent, 3 * f0 + corner_of(mesh.faces[f0], v), 3 * f1 + corner_of(mesh.faces[f1], v));
    }
  }
  std::vector<std::uint32_t> fan_vertex(parent.size(), kNone);
  std::vector<std::uint8_t> vertex_taken(mesh.positions.size(), 0);
  for (std::uint32_t c = 0; c < parent.size(); ++c) {
    const std::uint32_t root = find_root(parent, c);
    std::uint32_t& v = mesh.faces[c / 3][c % 3];
    if (fan_vertex[root] == kNone) {
      if (!vertex_taken[v]) {
        vertex_taken[v] = 1;
        fan_vertex[root] = v;
      } else {
        const Vec3f p = mesh.positions[v];  // copy first: push_back may reallocate
        mesh.positions.push_back(p);
        fan_vertex[root] = static_cast<std::uint32_t>(mesh.positions.size() - 1);
        ++report.non_manifold_vertices_split;
      }
    }
    v = fan_vertex[root];
  }
  return report;
}

SmoothReport smooth(TriMesh& mesh, const SmoothParams& params) {
  validate(params);
  check_indices(mesh, "smooth");
  SmoothReport report;
  report.iterations = params.iterations;
  report.sigma = params.sigma > 0.0 ? params.sigma : mean_edge_length(mesh);
  const std::size_t n = mesh.positions.size();
  if (mesh.faces.empty() || params.iterations == 0) {
    return report;
  }

  // One-ring over unique edges, as CSR, plus the boundary (edges with one face), built once.
  const EdgeIndex edges = index_edges(mesh);
  std::vector<std::uint32_t> faces_on(edges.ends.size(), 0);
  for (std::uint32_t e : edges.edge_of) {
    ++faces_on[e];
  }
  std::vector<std::uint32_t> offsets(n + 1, 0);
  std::vector<std::uint8_t> fixed(n, 0);
  for (std::size_t e = 0; e < edges.ends.size(); ++e) {
    const auto [a, b] = edges.ends[e];
    if (a == b) {
      continue;  // a degenerate face's self-edge is no neighbour
    }
    ++offsets[a + 1];
    ++offsets[b + 1];
    if (params.hold_boundary && faces_on[e] == 1) {
      fixed[a] = fixed[b] = 1;
    }
  }
  std::partial_sum(offsets.begin(), offsets.end(), offsets.begin());
  std::vector<std::uint32_t> ring(offsets.back());
  {
    std::vector<std::uint32_t> cursor(offsets.begin(), offsets.end() - 1);
    for (const auto& [a, b] : edges.ends) {
      if (a == b) {
        continue;
      }
      ring[cursor[a]++] = b;
      ring[cursor[b]++] = a;
    }
  }

  std::vector<Vec3d> cur(n);
  for (std::size_t v = 0; v < n; ++v) {
    cur[v] = mesh.positions[v].cast<double>();
  }
  std::vector<Vec3d> next = cur;
  const double inv_two_sigma2 =
      report.sigma > 0.0 ? 1.0 / (2.0 * report.sigma * report.sigma) : 0.0;

  // One Jacobi step of equation 1 with Gauss weights: every target is computed from `cur`, then
  // all are applied at once. The weights are shifted by the nearest neighbour's distance,
  // exp(-(d^2 - d_min^2) / 2 sigma^2): the normalised weights are the same, but their sum is at
  // least 1, so a small sigma cannot underflow every weight to zero and divide by zero.
  auto step = [&](double factor) {
    for (std::size_t v = 0; v < n; ++v) {
      const std::uint32_t begin = offsets[v], end = offsets[v + 1];
      if (fixed[v] || begin == end) {
        next[v] = cur[v];
        continue;
      }
      const Vec3d x = cur[v];
      double d2_min = std::numeric_limits<double>::infinity();
      for (std::uint32_t i = begin; i < end; ++i) {
        d2_min = std::min(d2_min, (cur[ring[i]] - x).squaredNorm());
      }
      Vec3d sum = Vec3d::Zero();
      double weight = 0.0;
      for (std::uint32_t i = begin; i < end; ++i) {
        const Vec3d& xj = cur[ring[i]];
        const double excess = (xj - x).squaredNorm() - d2_min;
        const double w = excess > 0.0 ? std::exp(-excess * inv_two_sigma2) : 1.0;
        sum += w * xj;
        weight += w;
      }
      next[v] = x + factor * (sum / weight - x);
    }
    cur.swap(next);
  };
  for (int it = 0; it < params.iterations; ++it) {
    step(params.lambda);
    if (params.taubin) {
      step(params.mu);
    }
  }

  double total = 0.0;
  std::size_t moved_over = 0;
  for (std::size_t v = 0; v < n; ++v) {
    const Vec3f p = cur[v].cast<float>();
    if (offsets[v] == offsets[v + 1]) {
      continue;  // unreferenced: not part of the surface
    }
    const double d = (p - mesh.positions[v]).cast<double>().norm();
    total += d;
    report.max_displacement = std::max(report.max_displacement, d);
    ++moved_over;
    mesh.positions[v] = p;
  }
  report.mean_displacement = moved_over > 0 ? total / static_cast<double>(moved_over) : 0.0;
  return report;
}

CleanReport clean(TriMesh& mesh, const CleanParams& params) {
  // Every parameter is checked before the mesh is touched, so a bad setting never leaves a
  // half-cleaned mesh behind.
  validate(params.fragments);
  validate(params.smoothing);
  CleanReport report;
  report.input_faces = mesh.faces.size();
  report.repair = repair(mesh);
  report.fragments = remove_fragments(mesh, params.fragments);
  report.smoothing = smooth(mesh, params.smoothing);
  report.output_faces = mesh.faces.size();
  return report;
}

}  // namespace booth::core
