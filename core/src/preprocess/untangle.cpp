// SPDX-License-Identifier: Apache-2.0
#include "booth/core/untangle.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

#include "booth/core/intersect.hpp"

namespace booth::core {
namespace {

constexpr std::uint32_t kGone = std::numeric_limits<std::uint32_t>::max();

struct State {
  TriMesh mesh;
  std::vector<std::uint8_t> fixed;   // per vertex
  std::vector<std::uint8_t> region;  // per face
  std::vector<std::uint32_t> map;    // input vertex -> vertex
  std::size_t pairs = 0;
  int rounds = 0;
  std::size_t faces_removed = 0, holes_filled = 0, fill_faces = 0;
};

IntersectionReport check(const State& s) {
  std::vector<std::uint32_t> faces;
  for (std::size_t f = 0; f < s.region.size(); ++f) {
    if (s.region[f] != 0) faces.push_back(static_cast<std::uint32_t>(f));
  }
  return self_intersections(s.mesh, faces);
}

// The faces around each vertex, compressed (CSR).
struct Fans {
  std::vector<std::uint32_t> start, faces;
};

Fans fans_of(const TriMesh& m) {
  Fans a;
  a.start.assign(m.positions.size() + 1, 0);
  for (const Face& t : m.faces) {
    for (const std::uint32_t v : t) ++a.start[v + 1];
  }
  for (std::size_t v = 0; v < m.positions.size(); ++v) a.start[v + 1] += a.start[v];
  a.faces.resize(a.start.back());
  std::vector<std::uint32_t> next(a.start.begin(), a.start.end() - 1);
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    for (const std::uint32_t v : m.faces[f]) a.faces[next[v]++] = static_cast<std::uint32_t>(f);
  }
  return a;
}

// Boundary edges leaving v among the faces not removed: more than one is a pinch.
std::size_t gaps_at(const TriMesh& m, const Fans& fans, const std::vector<std::uint8_t>& removed,
                    std::uint32_t v) {
  std::size_t gaps = 0;
  for (std::uint32_t i = fans.start[v]; i < fans.start[v + 1]; ++i) {
    const std::uint32_t f = fans.faces[i];
    if (removed[f] != 0) continue;
    const Face& t = m.faces[f];
    const std::size_t c = t[0] == v ? 0 : (t[1] == v ? 1 : 2);
    const std::uint32_t w = t[(c + 1) % 3];  // the edge v -> w; its twin w -> v in another face
    bool twin = false;
    for (std::uint32_t j = fans.start[v]; j < fans.start[v + 1] && !twin; ++j) {
      const std::uint32_t g = fans.faces[j];
      if (g == f || removed[g] != 0) continue;
      const Face& u = m.faces[g];
      for (std::size_t k = 0; k < 3; ++k) {
        if (u[k] == w && u[(k + 1) % 3] == v) twin = true;
      }
    }
    if (!twin) ++gaps;
  }
  return gaps;
}

// One round on `s` (see untangle.hpp); false where the round cannot be made (s then unusable).
bool one_round(State& s, const IntersectionReport& x, std::size_t rings, const FillParams& fp) {
  TriMesh& m = s.mesh;
  const std::size_t nv = m.positions.size();
  const std::size_t nf = m.faces.size();
  std::vector<std::uint8_t> mark(nv, 0);
  for (const auto& pair : x.found) {
    for (const std::uint32_t f : pair) {
      for (const std::uint32_t v : m.faces[f]) mark[v] = 1;
    }
  }
  for (std::size_t r = 0; r < rings; ++r) {
    std::vector<std::uint8_t> grown = mark;
    for (const Face& t : m.faces) {
      if (mark[t[0]] != 0 || mark[t[1]] != 0 || mark[t[2]] != 0) {
        for (const std::uint32_t v : t) grown[v] = 1;
      }
    }
    mark = std::move(grown);
  }
  auto is_fixed = [&](std::size_t f) {
    const Face& t = m.faces[f];
    return s.fixed[t[0]] != 0 || s.fixed[t[1]] != 0 || s.fixed[t[2]] != 0;
  };
  std::vector<std::uint8_t> removed(nf, 0);
  std::size_t count = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    const Face& t = m.faces[f];
    if ((mark[t[0]] != 0 || mark[t[1]] != 0 || mark[t[2]] != 0) && !is_fixed(f)) {
      removed[f] = 1;
      ++count;
    }
  }
  if (count == 0) return false;  // every face there holds a fixed vertex
  // Pinches: a vertex left with two gaps in its fan loses the rest of its fan.
  const Fans fans = fans_of(m);
  for (int pass = 0;; ++pass) {
    std::vector<std::uint32_t> pinched;
    for (std::uint32_t v = 0; v < nv; ++v) {
      if (fans.start[v] == fans.start[v + 1]) continue;
      bool touched = false;
      for (std::uint32_t i = fans.start[v]; i < fans.start[v + 1] && !touched; ++i) {
        touched = removed[fans.faces[i]] != 0;
      }
      if (touched && gaps_at(m, fans, removed, v) > 1) pinched.push_back(v);
    }
    if (pinched.empty()) break;
    if (pass >= 16) return false;
    for (const std::uint32_t v : pinched) {
      if (s.fixed[v] != 0) return false;
      for (std::uint32_t i = fans.start[v]; i < fans.start[v + 1]; ++i) {
        const std::uint32_t f = fans.faces[i];
        if (removed[f] != 0) continue;
        if (is_fixed(f)) return false;
        removed[f] = 1;
        ++count;
      }
    }
  }
  // Pieces cut off: only the component with the most faces stays (union-find over vertices).
  std::vector<std::uint32_t> parent(nv);
  std::iota(parent.begin(), parent.end(), 0U);
  auto find = [&](std::uint32_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (std::size_t f = 0; f < nf; ++f) {
    if (removed[f] != 0) continue;
    const Face& t = m.faces[f];
    parent[find(t[1])] = find(t[0]);
    parent[find(t[2])] = find(t[0]);
  }
  std::vector<std::uint32_t> size(nv, 0);
  for (std::size_t f = 0; f < nf; ++f) {
    if (removed[f] == 0) ++size[find(m.faces[f][0])];
  }
  const auto largest =
      static_cast<std::uint32_t>(std::max_element(size.begin(), size.end()) - size.begin());
  for (std::size_t f = 0; f < nf; ++f) {
    if (removed[f] != 0 || find(m.faces[f][0]) == largest) continue;
    if (is_fixed(f)) return false;
    removed[f] = 1;
    ++count;
  }
  std::size_t w = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    if (removed[f] != 0) continue;
    m.faces[w] = m.faces[f];
    s.region[w] = s.region[f];
    ++w;
  }
  m.faces.resize(w);
  s.region.resize(w);
  s.faces_removed += count;

  std::vector<BoundaryLoop> holes;
  try {
    for (BoundaryLoop& loop : boundary_loops(m)) {
      const bool kept = std::all_of(loop.vertices.begin(), loop.vertices.end(),
                                    [&](std::uint32_t v) { return s.fixed[v] != 0; });
      if (!kept) holes.push_back(std::move(loop));
    }
  } catch (const std::invalid_argument&) {
    return false;  // a pinch left at a fixed vertex
  }
  const std::size_t before = m.faces.size();
  FillParams checked = fp;
  checked.check_intersections = true;
  try {
    (void)fill_holes(m, holes, checked);
  } catch (const HoleError&) {
    return false;
  }
  s.holes_filled += holes.size();
  s.fill_faces += m.faces.size() - before;
  s.region.resize(m.faces.size(), 1);  // the patches are checked from now on
  s.fixed.resize(m.positions.size(), 0);
  const std::vector<std::uint32_t> to = remove_unreferenced_vertices(m);
  std::vector<std::uint8_t> fixed(m.positions.size(), 0);
  for (std::size_t v = 0; v < to.size(); ++v) {
    if (to[v] != kGone) fixed[to[v]] = s.fixed[v];
  }
  s.fixed = std::move(fixed);
  for (std::uint32_t& v : s.map) {
    if (v != kGone) v = to[v];
  }
  return true;
}

}  // namespace

UntangleReport untangle(TriMesh& mesh, std::span<const std::uint8_t> fixed,
                        std::span<const std::uint32_t> region, const UntangleParams& params) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!fixed.empty() && fixed.size() != mesh.positions.size()) {
    throw std::invalid_argument("untangle: " + std::to_string(fixed.size()) +
                                " fixed flags for a mesh of " +
                                std::to_string(mesh.positions.size()) + " vertices");
  }
  State s;
  s.mesh = mesh;
  s.fixed.assign(mesh.positions.size(), 0);
  if (!fixed.empty()) std::copy(fixed.begin(), fixed.end(), s.fixed.begin());
  s.region.assign(mesh.faces.size(), region.empty() ? 1 : 0);
  for (const std::uint32_t f : region) {
    if (f >= mesh.faces.size()) {
      throw std::out_of_range("untangle: region face " + std::to_string(f) + " of a mesh of " +
                              std::to_string(mesh.faces.size()) + " faces");
    }
    s.region[f] = 1;
  }
  s.map.resize(mesh.positions.size());
  std::iota(s.map.begin(), s.map.end(), 0U);
  IntersectionReport x = check(s);
  s.pairs = x.pairs;
  UntangleReport r;
  r.pairs_before = x.pairs;
  State best = s;
  for (int round = 1; round <= params.rounds && x.pairs > 0; ++round) {
    if (!one_round(s, x, params.rings + static_cast<std::size_t>(round - 1), params.fill)) break;
    s.rounds = round;
    x = check(s);
    s.pairs = x.pairs;
    if (s.pairs < best.pairs) best = s;
  }
  r.pairs_after = best.pairs;
  r.rounds = best.rounds;
  r.faces_removed = best.faces_removed;
  r.holes_filled = best.holes_filled;
  r.fill_faces = best.fill_faces;
  r.region_faces =
      static_cast<std::size_t>(std::count(best.region.begin(), best.region.end(), std::uint8_t{1}));
  r.vertex_map = std::move(best.map);
  mesh = std::move(best.mesh);
  r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace booth::core
