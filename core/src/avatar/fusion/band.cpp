// SPDX-License-Identifier: Apache-2.0
// Step 1 of the FCF fusion (fusion.cpp): the band next to a loop, the faces of a side within the
// band width of its neck loop, kept only when it is an annulus. See fusion/steps.hpp.
#include <algorithm>
#include <limits>
#include <optional>
#include <queue>
#include <unordered_set>
#include <utility>

#include "booth/core/topology.hpp"
#include "steps.hpp"

namespace booth::core::fusion_steps {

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

// Ring distance over the links (the public ring_distance, fusion.cpp, without building the
// adjacency again).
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

}  // namespace booth::core::fusion_steps
