// SPDX-License-Identifier: Apache-2.0
// The zipper fusion the booth had before the FCF fusion (fusion.cpp), kept as its fallback for a
// head whose neck band is no annulus (a reconstruction's noisy neck can hold a small handle): the
// bands are cut away by planes 5 mm from each loop, and up to 4 rows placed by eq. 6 along the
// surfaces' continuations are zipped to both rims. See fusion_zipper.hpp.
#include "fusion_zipper.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <string>
#include <unordered_map>

#include "booth/core/cut.hpp"
#include "booth/core/topology.hpp"

namespace booth::core {
namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr int kSmoothPasses = 8;

// One side after its band is removed.
struct Side {
  TriMesh mesh;
  std::vector<std::uint32_t> old_to_new;
  BoundaryLoop rim;
  std::size_t rings = 0, removed_vertices = 0, removed_faces = 0;
  bool by_plane = false;
};

// (ring_distance is fusion.cpp's, over the edges both ways. The copy this file had followed the
// faces' directed edges only; on its inputs, whose one boundary is the loop the search starts
// from, every other edge is there both ways, so the distances are the same.)

// Removes the faces touching a vertex closer than `rings` to the loop; where the rim would not
// stay one simple loop of a clean single-component mesh, tries one ring fewer.
Side remove_band(const TriMesh& mesh, const BoundaryLoop& loop, std::size_t rings) {
  const std::vector<std::size_t> d = ring_distance(mesh, loop);
  for (std::size_t k = rings; k > 0; --k) {
    Side s;
    s.mesh.positions = mesh.positions;
    for (const Face& f : mesh.faces) {
      if (d[f[0]] >= k && d[f[1]] >= k && d[f[2]] >= k) s.mesh.faces.push_back(f);
    }
    if (s.mesh.faces.empty()) continue;
    const TopologyReport topo = check_topology(s.mesh);
    if (!topo.clean() || topo.components != 1 || topo.boundary_loops != 1) continue;
    s.removed_faces = mesh.face_count() - s.mesh.face_count();
    s.old_to_new = remove_unreferenced_vertices(s.mesh);
    s.removed_vertices = mesh.vertex_count() - s.mesh.vertex_count();
    s.rim = boundary_loops(s.mesh)[0];
    s.rings = k;
    return s;
  }
  Side s;
  s.mesh = mesh;
  s.old_to_new.resize(mesh.vertex_count());
  for (std::size_t i = 0; i < mesh.vertex_count(); ++i)
    s.old_to_new[i] = static_cast<std::uint32_t>(i);
  s.rim = loop;
  return s;
}

// The band as the part within `width` of the loop's plane: a cut parallel to it (cut.hpp splits
// the faces it crosses), so the rim is a planar curve rather than the zig-zag of a ring of faces,
// which the zipper would fold across. nullopt when the cut is refused or leaves more than the one
// rim. Vertices are matched back by position for old_to_new (a vertex the cut snapped onto the
// plane, or added, has no old index).
std::optional<Side> remove_band_by_plane(const TriMesh& mesh, const BoundaryLoop& loop,
                                         double width) {
  const LoopShape shape = measure_loop(mesh, loop);
  if (shape.normal.isZero()) return std::nullopt;
  Side s;
  s.mesh = mesh;
  CutReport cut;
  try {
    cut = cut_by_plane(s.mesh, Plane{shape.centroid - width * shape.normal, shape.normal});
  } catch (const CutError&) {
    return std::nullopt;
  }
  const TopologyReport topo = check_topology(s.mesh);
  if (!topo.clean() || topo.components != 1 || topo.boundary_loops != 1) return std::nullopt;
  auto key = [](const Vec3f& p) { return std::array<float, 3>{p.x(), p.y(), p.z()}; };
  std::map<std::array<float, 3>, std::uint32_t> at;
  for (std::size_t v = 0; v < s.mesh.vertex_count(); ++v) {
    at.emplace(key(s.mesh.positions[v]), static_cast<std::uint32_t>(v));
  }
  s.old_to_new.assign(mesh.vertex_count(), kNone);
  std::size_t matched = 0;
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const auto it = at.find(key(mesh.positions[v]));
    if (it != at.end()) {
      s.old_to_new[v] = it->second;
      ++matched;
    }
  }
  s.removed_vertices = mesh.vertex_count() - matched;
  s.removed_faces = cut.faces_split + mesh.face_count() - cut.output_faces;
  s.rim = cut.loop;
  s.by_plane = true;
  return s;
}

// For each rim vertex, the unit direction in which the surface leaves it: the mean over its two
// rim edges u->v of (v - u) x n, n the edge's face normal, which points away from that face.
std::vector<Vec3d> rim_directions(const TriMesh& mesh, const BoundaryLoop& rim) {
  const std::size_t n = rim.vertices.size();
  std::unordered_map<std::uint32_t, std::size_t> at;
  for (std::size_t i = 0; i < n; ++i) at.emplace(rim.vertices[i], i);
  std::vector<Vec3d> dir(n, Vec3d::Zero());
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    const Face& face = mesh.faces[f];
    for (std::size_t e = 0; e < 3; ++e) {
      const std::uint32_t u = face[e];
      const std::uint32_t v = face[(e + 1) % 3];
      const auto it = at.find(u);
      if (it == at.end() || rim.vertices[(it->second + 1) % n] != v) continue;
      const Vec3d edge = (mesh.positions[v] - mesh.positions[u]).cast<double>();
      const Vec3d out = edge.cross(face_cross(mesh, f)).normalized();
      dir[it->second] += out;
      dir[(it->second + 1) % n] += out;
    }
  }
  for (Vec3d& d : dir) d.normalize();
  return dir;
}

// A closed polyline with per-vertex directions, sampled by normalised arc length.
struct Curve {
  std::vector<Vec3d> p, d;
  std::vector<double> t;  // t[i]: arc length to vertex i over the perimeter; t.size() = n + 1
  // By the angle about the axis through c along n where the curve winds once around it (so
  // that the two rims' columns face each other across the gap even where a rim is jagged or its
  // vertices uneven), made monotonic; by arc length otherwise.
  void build(const Vec3d& c, const Vec3d& n_axis) {
    const std::size_t n = p.size();
    t.assign(n + 1, 0.0);
    const Vec3d e1 = n_axis.unitOrthogonal();
    const Vec3d e2 = n_axis.cross(e1);
    auto angle = [&](const Vec3d& x) { return std::atan2((x - c).dot(e2), (x - c).dot(e1)); };
    double prev = angle(p[0]);
    for (std::size_t i = 0; i < n; ++i) {
      const double next = angle(p[(i + 1) % n]);
      double step = next - prev;
      step = std::remainder(step, 2.0 * std::numbers::pi);
      t[i + 1] = t[i] + step;
      prev = next;
    }
    const double total = t[n];
    if (std::abs(total) > std::numbers::pi) {
      for (std::size_t i = 1; i <= n; ++i) t[i] = std::max(t[i] / total, t[i - 1]);
      t[n] = 1.0;
      return;
    }
    for (std::size_t i = 0; i < n; ++i) t[i + 1] = t[i] + (p[(i + 1) % n] - p[i]).norm();
    for (double& x : t) x /= t[n];
  }
  // Taubin's lambda|mu smoothing (SIGGRAPH 1995) of the positions and averaging of the
  // directions along the curve, `passes` times: the rows between the rims follow the rims'
  // course, not the zig-zag a ring of faces leaves (the zipper joins the exact rims to the first
  // and last rows), and, unlike plain averaging, a coarse rim does not shrink.
  void smooth(int passes) {
    const std::size_t n = p.size();
    auto step = [&](double w) {
      std::vector<Vec3d> np(n);
      for (std::size_t i = 0; i < n; ++i) {
        np[i] = p[i] + w * (0.5 * (p[(i + n - 1) % n] + p[(i + 1) % n]) - p[i]);
      }
      p = std::move(np);
    };
    for (int k = 0; k < passes; ++k) {
      step(0.5);
      step(-0.53);
      std::vector<Vec3d> nd(n);
      for (std::size_t i = 0; i < n; ++i) {
        nd[i] = (0.25 * d[(i + n - 1) % n] + 0.5 * d[i] + 0.25 * d[(i + 1) % n]).normalized();
      }
      d = std::move(nd);
    }
  }
  void sample(double u, Vec3d& pos, Vec3d& dir) const {
    const std::size_t n = p.size();
    const auto it = std::upper_bound(t.begin(), t.end(), u);
    std::size_t i = static_cast<std::size_t>(std::max<std::ptrdiff_t>(it - t.begin() - 1, 0));
    i = std::min(i, n - 1);
    const double span = t[i + 1] - t[i];
    const double a = span > 0.0 ? (u - t[i]) / span : 0.0;
    pos = (1.0 - a) * p[i] + a * p[(i + 1) % n];
    dir = ((1.0 - a) * d[i] + a * d[(i + 1) % n]).normalized();
  }
};

Vec3d vector_area(const std::vector<Vec3d>& p) {
  Vec3d a = Vec3d::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) a += p[i].cross(p[(i + 1) % p.size()]);
  return a;
}

// Joins two closed rows (x toward the head, y toward the body, starting at matching points and
// running the same way) with triangles, always taking the shorter diagonal.
void zip(const std::vector<std::uint32_t>& x, const std::vector<std::uint32_t>& y,
         const std::vector<Vec3f>& pos, std::vector<Face>& out) {
  const std::size_t nx = x.size();
  const std::size_t ny = y.size();
  std::size_t i = 0;
  std::size_t j = 0;
  while (i < nx || j < ny) {
    const std::uint32_t xi = x[i % nx], xn = x[(i + 1) % nx];
    const std::uint32_t yj = y[j % ny], yn = y[(j + 1) % ny];
    const bool advance_x = j == ny || (i < nx && (pos[xn] - pos[yj]).squaredNorm() <=
                                                     (pos[yn] - pos[xi]).squaredNorm());
    if (advance_x) {
      out.push_back({xi, xn, yj});
      ++i;
    } else {
      out.push_back({yn, yj, xi});
      ++j;
    }
  }
}

// The zipper's settings: the band a plane cuts away (or, with band_width 0, the rings removed)
// and the most rows between the rims.
struct ZipperParams {
  double band_width = 0.005;
  std::size_t band_rings = 0;
  std::size_t max_rows = 4;
};

void check_head_flags(const TriMesh& head, std::span<const std::uint8_t> head_flags) {
  if (!head_flags.empty() && head_flags.size() != head.vertex_count()) {
    throw FusionError("fuse: " + std::to_string(head_flags.size()) + " head flags for " +
                      std::to_string(head.vertex_count()) + " head vertices");
  }
}

// One side with its band removed: by a plane where that works, else by rings.
Side cut_band(const TriMesh& m, const BoundaryLoop& loop, const ZipperParams& params) {
  if (params.band_width > 0.0) {
    if (std::optional<Side> s = remove_band_by_plane(m, loop, params.band_width)) return *s;
    return remove_band(m, loop, 0);
  }
  return remove_band(m, loop, params.band_rings);
}

// The output's start: the head's kept part, then the body's (its vertices from `offset`), and
// the head's flags following its kept vertices.
FusionResult join_sides(const Side& h, const Side& b, const TriMesh& head,
                        std::span<const std::uint8_t> head_flags) {
  FusionResult result;
  TriMesh& out = result.mesh;
  out.positions = h.mesh.positions;
  out.faces = h.mesh.faces;
  const auto offset = static_cast<std::uint32_t>(out.positions.size());
  out.positions.insert(out.positions.end(), b.mesh.positions.begin(), b.mesh.positions.end());
  for (Face f : b.mesh.faces) out.faces.push_back({f[0] + offset, f[1] + offset, f[2] + offset});
  result.flags.assign(out.positions.size(), 0);
  if (!head_flags.empty()) {
    for (std::size_t v = 0; v < head.vertex_count(); ++v) {
      if (h.old_to_new[v] != kNone) result.flags[h.old_to_new[v]] = head_flags[v];
    }
  }
  return result;
}

// A rim as a row of output vertices and as the curve through them.
struct RimRow {
  std::vector<std::uint32_t> v;
  Curve c;
};

// P: the head's rim against its boundary order.
RimRow head_row(const Side& h, const std::vector<Vec3f>& positions,
                const std::vector<Vec3d>& hdir) {
  const std::size_t np = h.rim.vertices.size();
  RimRow p;
  p.v.resize(np);
  for (std::size_t k = 0; k < np; ++k) {
    const std::size_t i = (np - k) % np;
    p.v[k] = h.rim.vertices[i];
    p.c.p.push_back(positions[p.v[k]].cast<double>());
    p.c.d.push_back(hdir[i]);
  }
  return p;
}

// The start: the body rim's vertex nearest in angle (about the body rim's axis) to x.
std::size_t nearest_in_angle(const Side& b, const LoopShape& axis, const Vec3d& x) {
  const Vec3d e1 = axis.normal.unitOrthogonal();
  const Vec3d e2 = axis.normal.cross(e1);
  auto angle = [&](const Vec3d& y) {
    return std::atan2((y - axis.centroid).dot(e2), (y - axis.centroid).dot(e1));
  };
  const double a0 = angle(x);
  std::size_t start = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < b.rim.vertices.size(); ++j) {
    const double dist = std::abs(std::remainder(
        angle(b.mesh.positions[b.rim.vertices[j]].cast<double>()) - a0, 2.0 * std::numbers::pi));
    if (dist < best) {
      best = dist;
      start = j;
    }
  }
  return start;
}

// Q: the body's rim in order from `start`, as output vertices (from `offset`).
RimRow body_row(const Side& b, const std::vector<Vec3f>& positions, const std::vector<Vec3d>& bdir,
                std::size_t start, std::uint32_t offset) {
  const std::size_t nq = b.rim.vertices.size();
  RimRow q;
  q.v.resize(nq);
  for (std::size_t k = 0; k < nq; ++k) {
    const std::size_t j = (start + k) % nq;
    q.v[k] = b.rim.vertices[j] + offset;
    q.c.p.push_back(positions[q.v[k]].cast<double>());
    q.c.d.push_back(bdir[j]);
  }
  return q;
}

// The two rims sampled at n matching points (a, da on the head's; bb, db on the body's), with
// the gaps between them.
struct RimSamples {
  std::vector<Vec3d> a, da, bb, db;
  double gap_sum = 0.0;
  double max_gap = 0.0;
};

RimSamples sample_rims(const Curve& cp, const Curve& cq, std::size_t n) {
  RimSamples s;
  s.a.resize(n);
  s.da.resize(n);
  s.bb.resize(n);
  s.db.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const double u = static_cast<double>(j) / static_cast<double>(n);
    cp.sample(u, s.a[j], s.da[j]);
    cq.sample(u, s.bb[j], s.db[j]);
    const double gap = (s.bb[j] - s.a[j]).norm();
    s.gap_sum += gap;
    s.max_gap = std::max(s.max_gap, gap);
  }
  return s;
}

// Rows: the rims' mean gap over their mean edge length, from 1 to max_rows.
std::size_t count_rows(const Side& h, const Side& b, const RimSamples& s, std::size_t n,
                       std::size_t max_rows) {
  const std::size_t np = h.rim.vertices.size();
  const std::size_t nq = b.rim.vertices.size();
  const double edge =
      (measure_loop(h.mesh, h.rim).perimeter + measure_loop(b.mesh, b.rim).perimeter) /
      static_cast<double>(np + nq);
  const double rows_wanted = std::round(s.gap_sum / static_cast<double>(n) / edge);
  return std::clamp<std::size_t>(rows_wanted < 1.0 ? 1 : static_cast<std::size_t>(rows_wanted), 1,
                                 max_rows);
}

// The rows - 1 rows between the rims placed by eq. 6 (their flags 0), and each zipped to the
// one before it: from the head's rim p, the last to the body's rim q.
void add_rows(const RimSamples& samples, std::size_t rows, const std::vector<std::uint32_t>& p,
              const std::vector<std::uint32_t>& q, FusionResult& result) {
  TriMesh& out = result.mesh;
  const std::vector<Vec3d>&a = samples.a, &da = samples.da, &bb = samples.bb, &db = samples.db;
  const std::size_t n = a.size();
  std::vector<std::uint32_t> prev = p;
  for (std::size_t r = 1; r < rows; ++r) {
    const double frac = static_cast<double>(r) / static_cast<double>(rows);
    const double s = 1.0 - frac;  // s = 1 - l / L
    const double f = fusion_blend(s);
    std::vector<std::uint32_t> row(n);
    for (std::size_t j = 0; j < n; ++j) {
      const double big_l = (bb[j] - a[j]).norm();
      const double l = frac * big_l;
      const Vec3d v1 = a[j] + l * da[j];
      const Vec3d v2 = bb[j] + (big_l - l) * db[j];
      row[j] = static_cast<std::uint32_t>(out.positions.size());
      out.positions.push_back((f * v1 + (1.0 - f) * v2).cast<float>());  // eq. 6
      result.flags.push_back(0);
    }
    zip(prev, row, out.positions, out.faces);
    prev = std::move(row);
  }
  zip(prev, q, out.positions, out.faces);
}

}  // namespace

FusionResult fuse_zipper(const TriMesh& head, const BoundaryLoop& head_loop, const TriMesh& body,
                         const BoundaryLoop& body_loop, std::span<const std::uint8_t> head_flags) {
  const ZipperParams params{};
  const auto t0 = std::chrono::steady_clock::now();
  check_head_flags(head, head_flags);
  const Side h = cut_band(head, head_loop, params);
  const Side b = cut_band(body, body_loop, params);

  FusionResult result = join_sides(h, b, head, head_flags);
  TriMesh& out = result.mesh;
  const auto offset = static_cast<std::uint32_t>(h.mesh.positions.size());

  // P: the head's rim against its boundary order; Q: the body's rim in order, from the vertex
  // nearest P's start (see the header on orientation).
  const std::vector<Vec3d> hdir = rim_directions(h.mesh, h.rim);
  const std::vector<Vec3d> bdir = rim_directions(b.mesh, b.rim);
  const std::size_t np = h.rim.vertices.size();
  const std::size_t nq = b.rim.vertices.size();
  RimRow p = head_row(h, out.positions, hdir);
  const LoopShape axis = measure_loop(b.mesh, b.rim);
  const std::size_t start = nearest_in_angle(b, axis, p.c.p[0]);
  RimRow q = body_row(b, out.positions, bdir, start, offset);
  if (vector_area(p.c.p).dot(vector_area(q.c.p)) <= 0.0) {
    throw FusionError(
        "fuse: the head's neck loop and the body's neck hole do not face each other (their "
        "rims wind the same way seen from the head): align the head first");
  }
  p.c.build(axis.centroid, axis.normal);
  q.c.build(axis.centroid, axis.normal);
  p.c.smooth(kSmoothPasses);
  q.c.smooth(kSmoothPasses);

  const std::size_t n = std::min(np, nq);  // the coarser rim: few vertices added
  const RimSamples samples = sample_rims(p.c, q.c, n);
  const std::size_t rows = count_rows(h, b, samples, n, params.max_rows);

  const std::size_t faces_before = out.faces.size();
  add_rows(samples, rows, p.v, q.v, result);

  FusionReport& rep = result.report;
  rep.f1_vertices = h.removed_vertices;
  rep.f1_faces = h.removed_faces;
  rep.f2_vertices = b.removed_vertices;
  rep.f2_faces = b.removed_faces;
  rep.head_rings = h.rings;
  rep.body_rings = b.rings;
  rep.fallback =
      "zipper: " + std::to_string(rows) + " rows, gap " + std::to_string(samples.max_gap);
  rep.vertices_added = (rows - 1) * n;
  rep.fc_vertices = np + nq + rep.vertices_added;
  rep.inherited_f1 = np;
  rep.inherited_f2 = nq;
  rep.vertex_change = static_cast<std::ptrdiff_t>(out.vertex_count()) -
                      static_cast<std::ptrdiff_t>(head.vertex_count() + body.vertex_count());
  rep.fc_faces = out.faces.size() - faces_before;
  rep.output_vertices = out.vertex_count();
  rep.output_faces = out.face_count();

  const TopologyReport topo = check_topology(out);
  if (!topo.clean() || topo.boundary_edges != 0 || topo.components != 1) {
    throw FusionError("fuse: the fused mesh is not closed, clean and in one piece: " +
                      topo.summary());
  }
  rep.fuse_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace booth::core
