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

// Index holds corner numbers (3F): 32 bits unless the mesh is too large for them.
template <class Index>
TopologyReport check(const TriMesh& mesh) {
  const std::size_t nv = mesh.positions.size();
  const std::size_t nf = mesh.faces.size();
  TopologyReport r;
  r.faces = nf;

  // Referenced vertices, components over shared vertices, degenerate faces.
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

  // The corners of each vertex, in face order.
  for (std::size_t v = 0; v < nv; ++v) {
    start[v + 1] += start[v];
  }
  std::vector<Index> corners(start[nv]);
  {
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
  }

  std::vector<Index> fan_of(3 * nf);  // a global fan number per corner
  Index fans = 0;
  std::vector<std::pair<Index, Index>> boundary;  // the corners at both ends of a boundary edge
  std::vector<Spoke<Index>> spokes;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> others;
  std::vector<Index> fan_number;
  DisjointSets<Index> local;
  for (std::size_t v = 0; v < nv; ++v) {
    const Index begin = start[v];
    const std::size_t n = start[v + 1] - begin;
    if (n == 0) {
      continue;
    }
    spokes.clear();
    others.clear();
    for (std::size_t j = 0; j < n; ++j) {
      const Index c = corners[begin + j];
      const Face& t = mesh.faces[c / 3];
      const std::size_t k = c % 3;
      const std::uint32_t next = t[(k + 1) % 3];
      const std::uint32_t prev = t[(k + 2) % 3];
      spokes.push_back({next, static_cast<Index>(j), true});
      spokes.push_back({prev, static_cast<Index>(j), false});
      if (next > v && prev > v) {
        others.emplace_back(std::min(next, prev), std::max(next, prev));
      }
    }
    std::sort(others.begin(), others.end());
    for (std::size_t i = 1; i < others.size(); ++i) {
      if (others[i] == others[i - 1]) {
        ++r.duplicate_faces;
      }
    }
    std::sort(spokes.begin(), spokes.end(), [](const Spoke<Index>& a, const Spoke<Index>& b) {
      return a.to != b.to ? a.to < b.to : a.local < b.local;
    });
    local.reset(n);
    for (std::size_t i = 0; i < spokes.size();) {
      std::size_t e = i + 1;
      while (e < spokes.size() && spokes[e].to == spokes[i].to) {
        ++e;
      }
      for (std::size_t k = i + 1; k < e; ++k) {
        local.unite(spokes[i].local, spokes[k].local);
      }
      if (spokes[i].to > v) {
        ++r.edges;
        const std::size_t count = e - i;
        if (count == 1) {
          ++r.boundary_edges;
          const Index c = corners[begin + spokes[i].local];
          const Face& t = mesh.faces[c / 3];
          const std::size_t at_to = t[0] == spokes[i].to ? 0 : t[1] == spokes[i].to ? 1 : 2;
          boundary.emplace_back(c, static_cast<Index>(c / 3 * 3 + at_to));
        } else if (count == 2) {
          if (spokes[i].outgoing == spokes[i + 1].outgoing) {
            ++r.inconsistent_edges;
          }
        } else {
          ++r.non_manifold_edges;
        }
      }
      i = e;
    }
    // Number this vertex's fans globally; more than one makes it non-manifold.
    fan_number.assign(n, std::numeric_limits<Index>::max());
    Index here = 0;
    for (std::size_t j = 0; j < n; ++j) {
      const Index root = local.find(static_cast<Index>(j));
      if (fan_number[root] == std::numeric_limits<Index>::max()) {
        fan_number[root] = fans + here++;
      }
      fan_of[corners[begin + j]] = fan_number[root];
    }
    fans += here;
    if (here > 1) {
      ++r.non_manifold_vertices;
    }
  }

  // Boundary loops: boundary edges join the fans at their ends; one class per loop.
  DisjointSets<Index> loops;
  loops.reset(fans);
  for (const auto& [a, b] : boundary) {
    loops.unite(fan_of[a], fan_of[b]);
  }
  std::vector<Index> roots;
  roots.reserve(boundary.size());
  for (const auto& [a, b] : boundary) {
    roots.push_back(loops.find(fan_of[a]));
  }
  std::sort(roots.begin(), roots.end());
  r.boundary_loops =
      static_cast<std::size_t>(std::unique(roots.begin(), roots.end()) - roots.begin());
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
