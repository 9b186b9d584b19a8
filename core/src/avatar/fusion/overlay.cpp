// SPDX-License-Identifier: Apache-2.0
// Step 3 of the FCF fusion (fusion.cpp): the merge of the two strips into Fc, the overlay of both
// (the original variant) or the seam between them (the improved one).
#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <utility>

#include "steps.hpp"

namespace booth::core::fusion_steps {
namespace {

constexpr double kSeam = 0.5;  // the improved variant's middle line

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

}  // namespace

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

}  // namespace booth::core::fusion_steps
