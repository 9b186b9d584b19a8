// SPDX-License-Identifier: Apache-2.0
// Tipsify: fan around a vertex, then move to the candidate vertex that will still be in the cache
// (or, at a dead end, the most recently used vertex with faces left); and the culling choice.

#include "booth/ui/draw_order.hpp"

#include <cstdint>
#include <deque>

#include "booth/core/topology.hpp"

namespace booth::ui {

std::vector<core::Face> cache_ordered_faces(std::span<const core::Face> faces, std::size_t vertices,
                                            std::size_t cache_size) {
  const std::size_t n = faces.size();
  // Vertex -> faces adjacency (compressed rows).
  std::vector<std::uint32_t> start(vertices + 1, 0), live(vertices, 0);
  for (const core::Face& f : faces) {
    for (const std::uint32_t v : f) ++live[v];
  }
  for (std::size_t v = 0; v < vertices; ++v) start[v + 1] = start[v] + live[v];
  std::vector<std::uint32_t> adjacency(start[vertices]);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::uint32_t f = 0; f < n; ++f) {
      for (const std::uint32_t v : faces[f]) adjacency[fill[v]++] = f;
    }
  }
  const auto k = static_cast<std::int64_t>(cache_size);
  std::vector<std::int64_t> stamp(vertices, 0);  // when the vertex last entered the cache
  std::int64_t time = k + 1;
  std::vector<std::uint8_t> emitted(n, 0);
  std::vector<std::uint32_t> dead_end;  // vertices recently used, for a restart
  std::vector<std::uint32_t> candidates;
  std::vector<core::Face> out;
  out.reserve(n);
  std::size_t cursor = 0;  // the next vertex in input order to restart from
  std::int64_t fan = vertices > 0 ? 0 : -1;
  while (fan >= 0) {
    candidates.clear();
    const auto f0 = static_cast<std::uint32_t>(fan);
    for (std::uint32_t a = start[f0]; a < start[f0 + 1]; ++a) {
      const std::uint32_t t = adjacency[a];
      if (emitted[t]) continue;
      emitted[t] = 1;
      out.push_back(faces[t]);
      for (const std::uint32_t v : faces[t]) {
        dead_end.push_back(v);
        candidates.push_back(v);
        --live[v];
        if (time - stamp[v] > k) stamp[v] = time++;
      }
    }
    // The next fan: the candidate that is still cached after its remaining faces are emitted,
    // the one that entered the cache earliest (it would leave first) preferred.
    std::int64_t best = -1, best_priority = -1;
    for (const std::uint32_t v : candidates) {
      if (live[v] == 0) continue;
      std::int64_t priority = 0;
      if (time - stamp[v] + 2 * std::int64_t(live[v]) <= k) priority = time - stamp[v];
      if (priority > best_priority) {
        best_priority = priority;
        best = v;
      }
    }
    if (best < 0) {
      while (!dead_end.empty() && best < 0) {
        const std::uint32_t v = dead_end.back();
        dead_end.pop_back();
        if (live[v] > 0) best = v;
      }
      while (best < 0 && cursor < vertices) {
        if (live[cursor] > 0) best = static_cast<std::int64_t>(cursor);
        ++cursor;
      }
    }
    fan = best;
  }
  return out;
}

double fifo_acmr(std::span<const core::Face> faces, std::size_t vertices, std::size_t cache_size) {
  if (faces.empty()) return 0.0;
  std::vector<std::uint8_t> cached(vertices, 0);
  std::deque<std::uint32_t> fifo;
  std::size_t misses = 0;
  for (const core::Face& f : faces) {
    for (const std::uint32_t v : f) {
      if (cached[v]) continue;
      ++misses;
      cached[v] = 1;
      fifo.push_back(v);
      if (fifo.size() > cache_size) {
        cached[fifo.front()] = 0;
        fifo.pop_front();
      }
    }
  }
  return double(misses) / double(faces.size());
}

HiddenFaces hidden_faces(const core::TriMesh& mesh) {
  const core::TopologyReport t = core::check_topology(mesh);
  if (t.boundary_edges != 0 || t.non_manifold_edges != 0 || t.inconsistent_edges != 0) {
    return HiddenFaces::kNone;
  }
  double volume = 0.0;  // six times the signed volume (divergence theorem)
  for (const core::Face& f : mesh.faces) {
    const Eigen::Vector3d a = mesh.positions[f[0]].cast<double>();
    const Eigen::Vector3d b = mesh.positions[f[1]].cast<double>();
    const Eigen::Vector3d c = mesh.positions[f[2]].cast<double>();
    volume += a.dot(b.cross(c));
  }
  return volume > 0.0   ? HiddenFaces::kBack
         : volume < 0.0 ? HiddenFaces::kFront
                        : HiddenFaces::kNone;
}

}  // namespace booth::ui
