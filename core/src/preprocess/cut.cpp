// SPDX-License-Identifier: Apache-2.0
#include "booth/core/cut.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numbers>
#include <numeric>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "booth/core/topology.hpp"
#include "text_format.hpp"

namespace booth::core {
namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | b;
}

using detail::num;
using detail::vec;

std::string plane_text(const Plane& p) {
  return "cut: plane through " + vec(p.point) + " with normal " + vec(p.normal);
}

class DisjointSets {
 public:
  explicit DisjointSets(std::size_t n) : parent_(n) {
    std::iota(parent_.begin(), parent_.end(), std::uint32_t{0});
  }
  std::uint32_t find(std::uint32_t x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);  // the smaller root wins: stable
  }

 private:
  std::vector<std::uint32_t> parent_;
};

// The two points where the plane {h = y} crosses face f, if it does; heights per vertex. A vertex
// exactly at y counts as above, so every crossed face has exactly two crossed edges.
bool section_segment(const TriMesh& mesh, const std::vector<double>& h, std::size_t f, double y,
                     Vec3d& x0, Vec3d& x1, std::uint64_t* e0 = nullptr,
                     std::uint64_t* e1 = nullptr) {
  const Face& t = mesh.faces[f];
  int found = 0;
  for (std::size_t c = 0; c < 3; ++c) {
    const std::uint32_t a = t[c];
    const std::uint32_t b = t[(c + 1) % 3];
    if ((h[a] < y) == (h[b] < y)) continue;
    // From the lower index, so both faces of an edge compute the same point.
    const std::uint32_t lo = std::min(a, b);
    const std::uint32_t hi = std::max(a, b);
    const double s = (y - h[lo]) / (h[hi] - h[lo]);
    const Vec3d pa = mesh.positions[lo].cast<double>();
    const Vec3d x = pa + s * (mesh.positions[hi].cast<double>() - pa);
    if (found == 0) {
      x0 = x;
      if (e0 != nullptr) *e0 = edge_key(a, b);
    } else {
      x1 = x;
      if (e1 != nullptr) *e1 = edge_key(a, b);
    }
    ++found;
  }
  return found == 2;
}

double section_perimeter(const TriMesh& mesh, const std::vector<double>& h, double y) {
  double sum = 0.0;
  Vec3d a;
  Vec3d b;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    if (section_segment(mesh, h, f, y, a, b)) sum += (b - a).norm();
  }
  return sum;
}

// The plane's normal and point, the snap and the input: what cut_by_plane accepts.
void check_cut_input(const TriMesh& mesh, const Plane& plane, const CutParams& params, double len,
                     const std::string& what) {
  if (!std::isfinite(len) || len == 0.0 || !plane.point.allFinite()) {
    throw CutError(what + ": the normal must be finite and not zero, the point finite");
  }
  if (!(params.snap >= 0.0 && params.snap <= 0.1)) {
    throw CutError(what + ": snap = " + num(params.snap) + ": must be in [0, 0.1]");
  }
  const TopologyReport in_topo = check_topology(mesh);
  if (!in_topo.clean()) {
    throw CutError(what + ": the input is not a clean manifold (" + in_topo.summary() +
                   "); repair() it first");
  }
}

// Each vertex's signed distance d from the plane (unit normal n, n . x = offset) and its side:
// -1 kept, 1 dropped, 0 on the plane (within eps). Throws when no referenced vertex is on one of
// the sides.
struct Sides {
  std::vector<double> d;
  std::vector<std::int8_t> side;
};

Sides classify_vertices(const TriMesh& mesh, const Vec3d& n, double offset, double eps,
                        const std::string& what) {
  const std::size_t nv = mesh.positions.size();
  Sides s;
  std::vector<double>& d = s.d;
  std::vector<std::int8_t>& side = s.side;
  d.assign(nv, 0.0);
  side.assign(nv, 0);
  std::vector<bool> referenced(nv, false);
  for (const Face& t : mesh.faces) {
    for (const std::uint32_t v : t) referenced[v] = true;
  }
  std::size_t below = 0;
  std::size_t above = 0;
  double dmin = std::numeric_limits<double>::infinity();
  double dmax = -dmin;
  for (std::size_t v = 0; v < nv; ++v) {
    d[v] = n.dot(mesh.positions[v].cast<double>()) - offset;
    side[v] = d[v] > eps ? 1 : d[v] < -eps ? -1 : 0;
    if (!referenced[v]) continue;
    below += side[v] < 0 ? 1 : 0;
    above += side[v] > 0 ? 1 : 0;
    dmin = std::min(dmin, d[v]);
    dmax = std::max(dmax, d[v]);
  }
  const std::string range = "signed distances from " + num(dmin) + " to " + num(dmax);
  if (below == 0) {
    throw CutError(what + ": misses the mesh: no vertex is on the kept side (" + range +
                   "), so nothing would be kept; the normal points away from the part kept");
  }
  if (above == 0) {
    throw CutError(what + ": misses the mesh: no vertex is on the dropped side (" + range +
                   "), so there is nothing to cut");
  }
  return s;
}

// The vertices on the plane moved onto it in `positions`, and flagged in the result; counts
// those that moved.
std::vector<bool> snap_to_plane(const TriMesh& mesh, const Sides& s, const Vec3d& n,
                                std::vector<Vec3f>& positions, std::size_t& snapped) {
  const std::size_t nv = mesh.positions.size();
  std::vector<bool> on_plane(nv, false);
  for (std::size_t v = 0; v < nv; ++v) {
    if (s.side[v] != 0) continue;
    on_plane[v] = true;
    if (s.d[v] != 0.0) {
      positions[v] = (mesh.positions[v].cast<double>() - s.d[v] * n).cast<float>();
      ++snapped;
    }
  }
  return on_plane;
}

// The points where the plane crosses the input's edges, each added to `out` (and flagged on the
// plane) the first time a face asks for it.
struct EdgeCrossings {
  const TriMesh& mesh;
  const std::vector<double>& d;
  TriMesh& out;
  std::vector<bool>& on_plane;
  std::unordered_map<std::uint64_t, std::uint32_t> crossing;

  std::uint32_t at(std::uint32_t a, std::uint32_t b) {
    const auto [it, inserted] = crossing.try_emplace(edge_key(a, b), kNone);
    if (inserted) {
      // From the lower index, so the point does not depend on which face asks first.
      const std::uint32_t lo = std::min(a, b);
      const std::uint32_t hi = std::max(a, b);
      const double s = d[lo] / (d[lo] - d[hi]);
      const Vec3d pa = mesh.positions[lo].cast<double>();
      const Vec3d x = pa + s * (mesh.positions[hi].cast<double>() - pa);
      it->second = static_cast<std::uint32_t>(out.positions.size());
      out.positions.push_back(x.cast<float>());
      on_plane.push_back(true);
    }
    return it->second;
  }
};

// A crossed face with one vertex on the plane: rotate it first, (z, a, b) with a and b on
// opposite sides; the kept part is one triangle.
void split_through_vertex(const Face& t, const std::vector<std::int8_t>& side, EdgeCrossings& cross,
                          std::vector<Face>& faces) {
  std::size_t k = 0;
  while (side[t[k]] != 0) ++k;
  const std::uint32_t z = t[k];
  const std::uint32_t a = t[(k + 1) % 3];
  const std::uint32_t b = t[(k + 2) % 3];
  const std::uint32_t x = cross.at(a, b);
  if (side[a] < 0) {
    faces.push_back({z, a, x});
  } else {
    faces.push_back({z, x, b});
  }
}

// A crossed face with no vertex on the plane: rotate the lone one (on side lone_side) first,
// (l, a, b); the kept part is a triangle or a quad.
void split_lone_vertex(const Face& t, const std::vector<std::int8_t>& side, int lone_side,
                       EdgeCrossings& cross, TriMesh& out) {
  auto sq = [&out](std::uint32_t a, std::uint32_t b) {
    return (out.positions[a] - out.positions[b]).cast<double>().squaredNorm();
  };
  std::size_t k = 0;
  while (side[t[k]] != lone_side) ++k;
  const std::uint32_t l = t[k];
  const std::uint32_t a = t[(k + 1) % 3];
  const std::uint32_t b = t[(k + 2) % 3];
  const std::uint32_t xa = cross.at(l, a);
  const std::uint32_t xb = cross.at(l, b);
  if (lone_side < 0) {
    out.faces.push_back({l, xa, xb});
  } else if (sq(xa, b) <= sq(a, xb)) {  // the quad (xa, a, b, xb) along its shorter diagonal
    out.faces.push_back({xa, a, b});
    out.faces.push_back({xa, b, xb});
  } else {
    out.faces.push_back({xa, a, xb});
    out.faces.push_back({a, b, xb});
  }
}

// The faces of the kept side into out.faces, those the plane crosses split (the crossing
// points appended to out.positions and on_plane); counts the split ones.
void cut_faces(const TriMesh& mesh, const Sides& s, TriMesh& out, std::vector<bool>& on_plane,
               std::size_t& faces_split) {
  const std::vector<std::int8_t>& side = s.side;
  EdgeCrossings cross{mesh, s.d, out, on_plane, {}};
  out.faces.reserve(mesh.faces.size());
  for (const Face& t : mesh.faces) {
    int neg = 0;
    int pos = 0;
    for (const std::uint32_t v : t) {
      neg += side[v] < 0 ? 1 : 0;
      pos += side[v] > 0 ? 1 : 0;
    }
    if (pos == 0) {
      if (neg > 0) out.faces.push_back(t);  // wholly kept; a face in the plane (neg == 0) goes
      continue;
    }
    if (neg == 0) continue;  // wholly dropped
    ++faces_split;
    if (neg + pos == 2) {
      split_through_vertex(t, side, cross, out.faces);
      continue;
    }
    split_lone_vertex(t, side, neg == 1 ? -1 : 1, cross, out);
  }
}

// The component to keep (its root in `sets`), by params.keep; kNone to keep them all.
std::uint32_t choose_component(const TriMesh& out, DisjointSets& sets,
                               const std::unordered_map<std::uint32_t, std::size_t>& faces_of,
                               const CutParams& params) {
  std::uint32_t chosen = kNone;
  if (params.keep == KeepPart::kLargest) {
    std::size_t most = 0;
    for (const auto& [root, count] : faces_of) {
      if (count > most || (count == most && root < chosen)) {
        most = count;
        chosen = root;
      }
    }
  } else if (params.keep == KeepPart::kNearest) {
    double best = std::numeric_limits<double>::infinity();
    for (const Face& t : out.faces) {
      for (const std::uint32_t v : t) {
        const double dist = (out.positions[v].cast<double>() - params.near).squaredNorm();
        if (dist < best) {
          best = dist;
          chosen = sets.find(v);
        }
      }
    }
  }
  return chosen;
}

// Components on the kept side, over shared vertices: all but the one params.keep chooses
// dropped from out.faces.
void keep_component(TriMesh& out, const CutParams& params, CutReport& r) {
  DisjointSets sets(out.positions.size());
  for (const Face& t : out.faces) {
    sets.unite(t[0], t[1]);
    sets.unite(t[0], t[2]);
  }
  std::unordered_map<std::uint32_t, std::size_t> faces_of;  // root -> face count
  for (const Face& t : out.faces) ++faces_of[sets.find(t[0])];
  r.components_found = faces_of.size();
  const std::uint32_t chosen = choose_component(out, sets, faces_of, params);
  if (chosen != kNone) {
    std::erase_if(out.faces, [&](const Face& t) { return sets.find(t[0]) != chosen; });
    r.components_dropped = r.components_found - 1;
  }
}

// The unreferenced vertices removed from out, the on-plane flags following the vertices.
std::vector<bool> compact(TriMesh& out, const std::vector<bool>& on_plane) {
  const std::vector<std::uint32_t> remap = remove_unreferenced_vertices(out);
  std::vector<bool> out_on_plane(out.positions.size(), false);
  for (std::size_t v = 0; v < remap.size(); ++v) {
    if (remap[v] != kNone) out_on_plane[remap[v]] = on_plane[v];
  }
  return out_on_plane;
}

// The result's boundary loops, those with an edge on the plane (the first into r.loop) and the
// others counted; throws where the cut leaves a mesh that is not clean or, with
// require_one_loop, not exactly one loop on the plane.
void find_plane_loops(const TriMesh& out, const std::vector<bool>& out_on_plane,
                      const CutParams& params, const std::string& what, CutReport& r) {
  const TopologyReport topo = check_topology(out);
  if (!topo.clean()) {
    throw CutError(what + ": the cut would leave a mesh that is not clean (" + topo.summary() +
                   "): the plane passes through a saddle vertex or along a crease; move it by a "
                   "small fraction of an edge");
  }
  const std::vector<BoundaryLoop> loops = boundary_loops(out);
  for (const BoundaryLoop& loop : loops) {
    bool on = false;
    const std::size_t m = loop.vertices.size();
    for (std::size_t j = 0; j < m && !on; ++j) {
      on = out_on_plane[loop.vertices[j]] && out_on_plane[loop.vertices[(j + 1) % m]];
    }
    if (on) {
      if (r.loops_on_plane++ == 0) r.loop = loop;
    } else {
      ++r.other_loops;
    }
  }
  if (params.require_one_loop && r.loops_on_plane == 0) {
    throw CutError(what + ": the part kept does not reach the plane (no boundary loop on it)");
  }
  if (params.require_one_loop && r.loops_on_plane > 1) {
    throw CutError(what + ": the kept part has " + std::to_string(r.loops_on_plane) +
                   " boundary loops on the plane, expected 1 (the plane crosses the mesh in " +
                   std::to_string(r.loops_on_plane) + " places: move or tilt it)");
  }
}

}  // namespace

CutReport cut_by_plane(TriMesh& mesh, const Plane& plane, const CutParams& params) {
  const std::string what = plane_text(plane);
  const double len = plane.normal.norm();
  check_cut_input(mesh, plane, params, len, what);

  CutReport r;
  r.input_faces = mesh.face_count();
  r.input_vertices = mesh.vertex_count();
  const Vec3d n = plane.normal / len;
  const double offset = n.dot(plane.point);
  const double eps = params.snap * mean_edge_length(mesh);
  const std::size_t nv = mesh.positions.size();
  const Sides sides = classify_vertices(mesh, n, offset, eps, what);

  TriMesh out;
  out.positions = mesh.positions;
  std::vector<bool> on_plane = snap_to_plane(mesh, sides, n, out.positions, r.vertices_snapped);
  cut_faces(mesh, sides, out, on_plane, r.faces_split);
  r.vertices_added = out.positions.size() - nv;

  keep_component(out, params, r);
  const std::vector<bool> out_on_plane = compact(out, on_plane);
  find_plane_loops(out, out_on_plane, params, what, r);
  for (const std::uint32_t v : r.loop.vertices) {
    r.max_loop_distance =
        std::max(r.max_loop_distance, std::abs(n.dot(out.positions[v].cast<double>()) - offset));
  }
  r.output_faces = out.face_count();
  r.output_vertices = out.vertex_count();
  mesh = std::move(out);
  return r;
}

double SectionCurve::roundness() const {
  return perimeter > 0.0 ? 4.0 * std::numbers::pi * area / (perimeter * perimeter) : 0.0;
}

std::vector<SectionCurve> plane_section(const TriMesh& mesh, const Plane& plane) {
  const double len = plane.normal.norm();
  if (!std::isfinite(len) || len == 0.0 || !plane.point.allFinite()) {
    throw CutError("plane_section: plane through " + vec(plane.point) + " with normal " +
                   vec(plane.normal) +
                   ": the normal must be finite and not zero, the point finite");
  }
  const Vec3d n = plane.normal / len;
  std::vector<double> h(mesh.positions.size());
  for (std::size_t v = 0; v < h.size(); ++v) h[v] = n.dot(mesh.positions[v].cast<double>());
  const double y = n.dot(plane.point);
  // Each crossed face's segment, oriented along n x (face normal) so that the segments of one
  // curve run one way round it; the curves are the classes of segments sharing a crossed edge.
  struct Segment {
    Vec3d a, b;
    std::uint32_t e0, e1;
  };
  std::vector<Segment> segs;
  std::unordered_map<std::uint64_t, std::uint32_t> edge_index;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    Vec3d a;
    Vec3d b;
    std::uint64_t k0 = 0;
    std::uint64_t k1 = 0;
    if (!section_segment(mesh, h, f, y, a, b, &k0, &k1)) continue;
    if ((b - a).dot(n.cross(face_cross(mesh, f))) < 0.0) {
      std::swap(a, b);
      std::swap(k0, k1);
    }
    const auto i0 = edge_index.try_emplace(k0, static_cast<std::uint32_t>(edge_index.size()));
    const auto i1 = edge_index.try_emplace(k1, static_cast<std::uint32_t>(edge_index.size()));
    segs.push_back({a, b, i0.first->second, i1.first->second});
  }
  DisjointSets sets(edge_index.size());
  std::vector<std::uint8_t> uses(edge_index.size(), 0);
  for (const Segment& s : segs) {
    sets.unite(s.e0, s.e1);
    ++uses[s.e0];
    ++uses[s.e1];
  }
  std::unordered_map<std::uint32_t, std::size_t> curve_of;
  std::vector<SectionCurve> curves;
  std::vector<double> signed_area;
  for (const Segment& s : segs) {
    const auto [it, fresh] = curve_of.try_emplace(sets.find(s.e0), curves.size());
    if (fresh) {
      curves.emplace_back();
      signed_area.push_back(0.0);
    }
    SectionCurve& c = curves[it->second];
    // An edge crossed by one face only is a boundary edge: the curve runs into a hole there.
    if (uses[s.e0] != 2 || uses[s.e1] != 2) c.closed = false;
    const double l = (s.b - s.a).norm();
    c.perimeter += l;
    c.centroid += 0.5 * l * (s.a + s.b);
    ++c.segments;
    // Green's theorem in the plane: the area is half the sum of a x b along the curve.
    signed_area[it->second] += 0.5 * n.dot(s.a.cross(s.b));
  }
  for (std::size_t i = 0; i < curves.size(); ++i) {
    curves[i].area = std::abs(signed_area[i]);
    if (curves[i].perimeter > 0.0) curves[i].centroid /= curves[i].perimeter;
  }
  std::sort(curves.begin(), curves.end(),
            [](const SectionCurve& p, const SectionCurve& q) { return p.area > q.area; });
  return curves;
}

SectionFit fit_narrowest_section(const TriMesh& mesh, const SectionSearch& search) {
  const double len = search.up.norm();
  if (!std::isfinite(len) || len == 0.0) {
    throw CutError("fit_narrowest_section: up = " + vec(search.up) +
                   ": must be finite and not zero");
  }
  if (!(search.search >= 0.0) || !std::isfinite(search.height)) {
    throw CutError("fit_narrowest_section: height " + num(search.height) + ", search " +
                   num(search.search) + ": the height must be finite and the search at least 0");
  }
  if (search.samples != 0 && search.samples < 3) {
    throw CutError("fit_narrowest_section: samples = " + std::to_string(search.samples) +
                   ": must be 0 (automatic) or at least 3");
  }
  const Vec3d up = search.up / len;
  std::vector<double> h(mesh.positions.size());
  for (std::size_t v = 0; v < h.size(); ++v) h[v] = up.dot(mesh.positions[v].cast<double>());
  double hmin = std::numeric_limits<double>::infinity();
  double hmax = -hmin;
  for (const Face& t : mesh.faces) {
    for (const std::uint32_t v : t) {
      hmin = std::min(hmin, h[v]);
      hmax = std::max(hmax, h[v]);
    }
  }
  SectionFit fit;
  fit.window_min = std::max(search.height - search.search, hmin);
  fit.window_max = std::min(search.height + search.search, hmax);
  const bool misses = search.search > 0.0 ? !(fit.window_min < fit.window_max)
                                          : !(search.height > hmin && search.height < hmax);
  if (misses) {
    throw CutError("fit_narrowest_section: the heights " + num(search.height - search.search) +
                   " to " + num(search.height + search.search) +
                   " along up miss the mesh, whose heights span " + num(hmin) + " to " + num(hmax));
  }

  double best_y = search.height;
  double best_p = std::numeric_limits<double>::infinity();
  if (search.search > 0.0) {
    std::size_t count = search.samples;
    if (count == 0) {
      const double step = 0.25 * mean_edge_length(mesh);
      const double want = step > 0.0 ? std::ceil((fit.window_max - fit.window_min) / step) : 0.0;
      count = static_cast<std::size_t>(std::clamp(want, 32.0, 400.0)) + 1;
    }
    fit.samples = count;
    const double width = fit.window_max - fit.window_min;
    auto y_of = [&](std::size_t i) {
      return fit.window_min + width * static_cast<double>(i) / static_cast<double>(count - 1);
    };
    std::size_t best_i = count;
    for (std::size_t i = 0; i < count; ++i) {
      const double p = section_perimeter(mesh, h, y_of(i));
      if (p > 0.0 && p < best_p) {  // 0: no section (at the very end of the mesh)
        best_p = p;
        best_i = i;
      }
    }
    if (best_i == count) {
      throw CutError("fit_narrowest_section: no section of the mesh between heights " +
                     num(fit.window_min) + " and " + num(fit.window_max));
    }
    best_y = y_of(best_i);
    // Golden-section refinement between the neighbouring samples.
    double a = y_of(best_i == 0 ? 0 : best_i - 1);
    double b = y_of(std::min(best_i + 1, count - 1));
    const double g = (std::sqrt(5.0) - 1.0) / 2.0;
    double c = b - g * (b - a);
    double e = a + g * (b - a);
    double pc = section_perimeter(mesh, h, c);
    double pe = section_perimeter(mesh, h, e);
    for (int it = 0; it < 40 && b - a > 1e-9 * (hmax - hmin); ++it) {
      if ((pc > 0.0 && pc < pe) || pe <= 0.0) {
        b = e;
        e = c;
        pe = pc;
        c = b - g * (b - a);
        pc = section_perimeter(mesh, h, c);
      } else {
        a = c;
        c = e;
        pc = pe;
        e = a + g * (b - a);
        pe = section_perimeter(mesh, h, e);
      }
    }
    const double y = 0.5 * (a + b);
    const double p = section_perimeter(mesh, h, y);
    if (p > 0.0 && p < best_p) best_y = y;
  }

  // The chosen section: its perimeter, curves and centroid.
  fit.height = best_y;
  std::unordered_map<std::uint64_t, std::uint32_t> edge_index;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> links;
  Vec3d weighted = Vec3d::Zero();
  Vec3d x0;
  Vec3d x1;
  std::uint64_t e0 = 0;
  std::uint64_t e1 = 0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    if (!section_segment(mesh, h, f, best_y, x0, x1, &e0, &e1)) continue;
    const double seg = (x1 - x0).norm();
    fit.perimeter += seg;
    weighted += 0.5 * seg * (x0 + x1);
    const auto i0 = edge_index.try_emplace(e0, static_cast<std::uint32_t>(edge_index.size()));
    const auto i1 = edge_index.try_emplace(e1, static_cast<std::uint32_t>(edge_index.size()));
    links.emplace_back(i0.first->second, i1.first->second);
  }
  DisjointSets curves(edge_index.size());
  for (const auto& [a, b] : links) curves.unite(a, b);
  for (std::uint32_t i = 0; i < edge_index.size(); ++i) fit.curves += curves.find(i) == i ? 1 : 0;
  const Vec3d centroid = fit.perimeter > 0.0 ? Vec3d(weighted / fit.perimeter) : Vec3d(up * best_y);
  // The centroid lies on the plane up to rounding; project it so the plane is exactly at best_y.
  fit.plane.point = centroid - (up.dot(centroid) - best_y) * up;
  fit.plane.normal = up;
  return fit;
}

}  // namespace booth::core
