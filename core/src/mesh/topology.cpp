// SPDX-License-Identifier: Apache-2.0
#include "booth/core/topology.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

// How the counts are made: one pass over the vertices, each with the list of its face corners
// (a vertex -> corner table built in O(F)), so that all work is local to a vertex's neighbourhood.
//  * A face that repeats a vertex index is not a triangle: it counts as a face and as degenerate,
//    its vertices count as referenced and connect components, and it takes part in nothing else
//    (no edges, fans, duplicates). A zero-area face with three distinct vertices is a triangle in
//    every other respect.
//  * At vertex v, each corner contributes two spokes, to the face's next and previous vertex.
//    Spokes to the same w are the faces on edge (v, w); the edge is classified at its lower end.
//    Corners whose faces share an edge at v are one fan (a union-find over v's corners only);
//    more than one fan makes v non-manifold. Faces on a non-manifold edge are joined through it.
//  * Duplicates are found at each face's lowest vertex, by its two other vertices.
//  * Boundary loops are counted on the surface with every vertex split into its fans: each
//    boundary edge joins the fans at its two ends, and each resulting class is one loop. On a
//    manifold boundary that is the number of closed boundary curves; a bowtie vertex joining two
//    rims gives two loops, as it will after repair() splits it.

namespace booth::core {
namespace {

// Union-find over indices 0..n-1 with path halving; the smaller root wins, so roots are stable.
template <class Index>
class DisjointSets {
 public:
  void reset(std::size_t n) {
    parent_.resize(n);
    std::iota(parent_.begin(), parent_.end(), Index{0});
  }
  Index find(Index x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }
  void unite(Index a, Index b) {
    a = find(a);
    b = find(b);
    if (a != b) {
      parent_[std::max(a, b)] = std::min(a, b);
    }
  }

 private:
  std::vector<Index> parent_;
};

template <class Index>
struct Spoke {
  std::uint32_t to;  // the other vertex of the edge
  Index local;       // which of the vertex's corners (faces in file order)
  bool outgoing;     // the face runs v -> to along this edge
};

bool repeats_vertex(const Face& t) {
  return t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
}

std::string plural(std::size_t n, const char* one, const char* many) {
  std::ostringstream s;
  s << n << ' ' << (n == 1 ? one : many);
  return s.str();
}

// Referenced vertices, components over shared vertices, degenerate faces. Returns the number of
// triangle corners at each vertex v in element v + 1 (nv + 1 elements, the first 0).
template <class Index>
std::vector<Index> count_vertices(const TriMesh& mesh, TopologyReport& r) {
  const std::size_t nv = mesh.positions.size();
  const std::size_t nf = mesh.faces.size();
  std::vector<bool> referenced(nv, false);
  DisjointSets<std::uint32_t> components;
  components.reset(nv);
  std::vector<Index> start(nv + 1, 0);
  for (std::size_t f = 0; f < nf; ++f) {
    const Face& t = mesh.faces[f];
    for (const std::uint32_t v : t) {
      referenced[v] = true;
    }
    components.unite(t[0], t[1]);
    components.unite(t[0], t[2]);
    if (repeats_vertex(t)) {
      ++r.degenerate_faces;
      continue;
    }
    if (face_cross(mesh, f) == Vec3d::Zero()) {
      ++r.degenerate_faces;  // exactly zero area
    }
    for (const std::uint32_t v : t) {
      ++start[v + 1];
    }
  }
  for (std::size_t v = 0; v < nv; ++v) {
    if (!referenced[v]) {
      continue;
    }
    ++r.vertices;
    if (components.find(static_cast<std::uint32_t>(v)) == v) {
      ++r.components;
    }
  }
  return start;
}

// The corners of each vertex, in face order: those of v at [start[v], start[v + 1]). Turns the
// counts count_vertices left in `start` into those offsets.
template <class Index>
std::vector<Index> vertex_corners(const TriMesh& mesh, std::vector<Index>& start) {
  const std::size_t nv = mesh.positions.size();
  const std::size_t nf = mesh.faces.size();
  for (std::size_t v = 0; v < nv; ++v) {
    start[v + 1] += start[v];
  }
  std::vector<Index> corners(start[nv]);
  std::vector<Index> next(start.begin(), start.end() - 1);
  for (std::size_t f = 0; f < nf; ++f) {
    const Face& t = mesh.faces[f];
    if (repeats_vertex(t)) {
      continue;
    }
    for (std::size_t k = 0; k < 3; ++k) {
      corners[next[t[k]]++] = static_cast<Index>(3 * f + k);
    }
  }
  return corners;
}

// The fans of every vertex, numbered globally, and the boundary edges between them.
template <class Index>
struct Fans {
  std::vector<Index> fan_of;                      // a global fan number per corner
  Index count = 0;                                // fans in all
  std::vector<std::pair<Index, Index>> boundary;  // the corners at both ends of a boundary edge
};

// One vertex's corners, for the per-vertex steps: corners[begin .. begin + n).
template <class Index>
struct VertexCorners {
  std::size_t v;
  Index begin;
  std::size_t n;
};

// Scratch space of the per-vertex steps, kept across vertices so it is allocated once.
template <class Index>
struct VertexScratch {
  std::vector<Spoke<Index>> spokes;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> others;
  std::vector<Index> fan_number;
  DisjointSets<Index> local;
};

// The two spokes of each of v's corners, and for the faces whose other two vertices are both
// above v (v is their lowest), those two vertices.
template <class Index>
void gather_spokes(const TriMesh& mesh, const std::vector<Index>& corners,
                   const VertexCorners<Index>& at, VertexScratch<Index>& s) {
  s.spokes.clear();
  s.others.clear();
  for (std::size_t j = 0; j < at.n; ++j) {
    const Index c = corners[at.begin + j];
    const Face& t = mesh.faces[c / 3];
    const std::size_t k = c % 3;
    const std::uint32_t next = t[(k + 1) % 3];
    const std::uint32_t prev = t[(k + 2) % 3];
    s.spokes.push_back({next, static_cast<Index>(j), true});
    s.spokes.push_back({prev, static_cast<Index>(j), false});
    if (next > at.v && prev > at.v) {
      s.others.emplace_back(std::min(next, prev), std::max(next, prev));
    }
  }
}

// Duplicate faces at their lowest vertex: the same two other vertices twice. Sorts `others`.
std::size_t count_duplicates(std::vector<std::pair<std::uint32_t, std::uint32_t>>& others) {
  std::sort(others.begin(), others.end());
  std::size_t duplicates = 0;
  for (std::size_t i = 1; i < others.size(); ++i) {
    if (others[i] == others[i - 1]) {
      ++duplicates;
    }
  }
  return duplicates;
}

// The edge from v along the spokes [i, e) (all to the same vertex, above v): counted and
// classified by its number of faces; a boundary edge is kept by the corners at its two ends.
template <class Index>
void classify_edge(const TriMesh& mesh, const std::vector<Index>& corners,
                   const VertexCorners<Index>& at, const std::vector<Spoke<Index>>& spokes,
                   std::size_t i, std::size_t e, TopologyReport& r, Fans<Index>& fans) {
  ++r.edges;
  const std::size_t count = e - i;
  if (count == 1) {
    ++r.boundary_edges;
    const Index c = corners[at.begin + spokes[i].local];
    const Face& t = mesh.faces[c / 3];
    const std::size_t at_to = t[0] == spokes[i].to ? 0 : t[1] == spokes[i].to ? 1 : 2;
    fans.boundary.emplace_back(c, static_cast<Index>(c / 3 * 3 + at_to));
  } else if (count == 2) {
    if (spokes[i].outgoing == spokes[i + 1].outgoing) {
      ++r.inconsistent_edges;
    }
  } else {
    ++r.non_manifold_edges;
  }
}

// Groups v's spokes by their other vertex: the corners on one edge join one fan (s.local), and
// each edge is classified at its lower end.
template <class Index>
void join_fans_along_edges(const TriMesh& mesh, const std::vector<Index>& corners,
                           const VertexCorners<Index>& at, VertexScratch<Index>& s,
                           TopologyReport& r, Fans<Index>& fans) {
  std::vector<Spoke<Index>>& spokes = s.spokes;
  std::sort(spokes.begin(), spokes.end(), [](const Spoke<Index>& a, const Spoke<Index>& b) {
    return a.to != b.to ? a.to < b.to : a.local < b.local;
  });
  s.local.reset(at.n);
  for (std::size_t i = 0; i < spokes.size();) {
    std::size_t e = i + 1;
    while (e < spokes.size() && spokes[e].to == spokes[i].to) {
      ++e;
    }
    for (std::size_t k = i + 1; k < e; ++k) {
      s.local.unite(spokes[i].local, spokes[k].local);
    }
    if (spokes[i].to > at.v) {
      classify_edge(mesh, corners, at, spokes, i, e, r, fans);
    }
    i = e;
  }
}

// Number this vertex's fans globally; more than one makes it non-manifold.
template <class Index>
void number_fans(const std::vector<Index>& corners, const VertexCorners<Index>& at,
                 VertexScratch<Index>& s, TopologyReport& r, Fans<Index>& fans) {
  s.fan_number.assign(at.n, std::numeric_limits<Index>::max());
  Index here = 0;
  for (std::size_t j = 0; j < at.n; ++j) {
    const Index root = s.local.find(static_cast<Index>(j));
    if (s.fan_number[root] == std::numeric_limits<Index>::max()) {
      s.fan_number[root] = fans.count + here++;
    }
    fans.fan_of[corners[at.begin + j]] = s.fan_number[root];
  }
  fans.count += here;
  if (here > 1) {
    ++r.non_manifold_vertices;
  }
}

// Edges, duplicates and fans, one vertex at a time over its corners.
template <class Index>
Fans<Index> find_fans(const TriMesh& mesh, const std::vector<Index>& start,
                      const std::vector<Index>& corners, TopologyReport& r) {
  const std::size_t nv = mesh.positions.size();
  Fans<Index> fans;
  fans.fan_of.resize(3 * mesh.faces.size());
  VertexScratch<Index> scratch;
  for (std::size_t v = 0; v < nv; ++v) {
    const VertexCorners<Index> at{v, start[v], start[v + 1] - start[v]};
    if (at.n == 0) {
      continue;
    }
    gather_spokes(mesh, corners, at, scratch);
    r.duplicate_faces += count_duplicates(scratch.others);
    join_fans_along_edges(mesh, corners, at, scratch, r, fans);
    number_fans(corners, at, scratch, r, fans);
  }
  return fans;
}

// Boundary loops: boundary edges join the fans at their ends; one class per loop.
template <class Index>
std::size_t count_boundary_loops(const Fans<Index>& fans) {
  DisjointSets<Index> loops;
  loops.reset(fans.count);
  for (const auto& [a, b] : fans.boundary) {
    loops.unite(fans.fan_of[a], fans.fan_of[b]);
  }
  std::vector<Index> roots;
  roots.reserve(fans.boundary.size());
  for (const auto& [a, b] : fans.boundary) {
    roots.push_back(loops.find(fans.fan_of[a]));
  }
  std::sort(roots.begin(), roots.end());
  return static_cast<std::size_t>(std::unique(roots.begin(), roots.end()) - roots.begin());
}

// Index holds corner numbers (3F): 32 bits unless the mesh is too large for them.
template <class Index>
TopologyReport check(const TriMesh& mesh) {
  TopologyReport r;
  r.faces = mesh.faces.size();
  std::vector<Index> start = count_vertices<Index>(mesh, r);
  const std::vector<Index> corners = vertex_corners(mesh, start);
  const Fans<Index> fans = find_fans(mesh, start, corners, r);
  r.boundary_loops = count_boundary_loops(fans);
  return r;
}

}  // namespace

std::string TopologyReport::summary() const {
  std::ostringstream s;
  s << plural(faces, "face", "faces") << ", " << plural(vertices, "vertex", "vertices") << ", "
    << plural(edges, "edge", "edges") << ", " << plural(components, "component", "components")
    << ", ";
  if (boundary_edges == 0) {
    s << "closed";
  } else {
    s << plural(boundary_edges, "boundary edge", "boundary edges") << " in "
      << plural(boundary_loops, "loop", "loops");
  }
  s << "; ";
  if (clean()) {
    s << "clean";
  } else {
    const char* sep = "";
    auto issue = [&](std::size_t n, const char* one, const char* many) {
      if (n == 0) {
        return;
      }
      s << sep << plural(n, one, many);
      sep = ", ";
    };
    issue(non_manifold_edges, "non-manifold edge", "non-manifold edges");
    issue(non_manifold_vertices, "non-manifold vertex", "non-manifold vertices");
    issue(duplicate_faces, "duplicate face", "duplicate faces");
    issue(degenerate_faces, "degenerate face", "degenerate faces");
    issue(inconsistent_edges, "inconsistently oriented edge", "inconsistently oriented edges");
  }
  return s.str();
}

TopologyReport check_topology(const TriMesh& mesh) {
  const std::size_t nv = mesh.positions.size();
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (const std::uint32_t v : mesh.faces[f]) {
      if (v >= nv) {
        std::ostringstream s;
        s << "check_topology: face " << f << " references vertex " << v << ", but the mesh has "
          << nv << " vertices";
        throw std::invalid_argument(s.str());
      }
    }
  }
  if (mesh.faces.size() < std::numeric_limits<std::uint32_t>::max() / 3) {
    return check<std::uint32_t>(mesh);
  }
  return check<std::uint64_t>(mesh);
}

}  // namespace booth::core
