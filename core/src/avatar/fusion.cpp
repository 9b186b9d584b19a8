// SPDX-License-Identifier: Apache-2.0
// The FCF fusion (fusion.hpp): the inputs checked, the steps run (fusion/: band.cpp, strip.cpp,
// overlay.cpp), the output assembled from the merge; the public API. The zipper: fusion_zipper.cpp.
#include "booth/core/fusion.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "booth/core/intersect.hpp"
#include "booth/core/topology.hpp"
#include "booth/core/untangle.hpp"
#include "fusion/steps.hpp"
#include "fusion_zipper.hpp"

namespace booth::core {

using namespace fusion_steps;  // the steps' types and functions (fusion/steps.hpp)

namespace {

constexpr double kOverlap = 0.05;  // e of the header: how far each map reaches past the other

std::vector<std::uint32_t> sorted(std::vector<std::uint32_t> v) {
  std::sort(v.begin(), v.end());
  return v;
}

void check_input(const TriMesh& mesh, const BoundaryLoop& loop, const char* name) {
  const TopologyReport topo = check_topology(mesh);
  const std::string what = std::string("fuse: the ") + name;
  if (!topo.clean()) throw FusionError(what + " is not a clean 2-manifold: " + topo.summary());
  if (topo.components != 1) {
    throw FusionError(what + " has " + std::to_string(topo.components) +
                      " components, expected 1: " + topo.summary());
  }
  if (topo.boundary_loops != 1) {
    throw FusionError(what + " has " + std::to_string(topo.boundary_loops) +
                      " boundary loops, expected exactly 1 (its neck): " + topo.summary());
  }
  const std::vector<BoundaryLoop> loops = boundary_loops(mesh);
  if (sorted(loops[0].vertices) != sorted(loop.vertices)) {
    throw FusionError(what + "'s given loop (" + std::to_string(loop.vertices.size()) +
                      " vertices) is not its boundary loop (" +
                      std::to_string(loops[0].vertices.size()) + " vertices)");
  }
}

// ---------------------------------------------------------------------------------------------
// Assembly helpers.

// A face whose edges carry extra points (collinear with them): a convex polygon, triangulated by
// clipping ears until a triangle is left.
void triangulate_polygon(std::vector<std::uint32_t> poly, const std::vector<Vec3f>& pos,
                         const Vec3d& normal, std::vector<Face>& out) {
  while (poly.size() > 3) {
    const std::size_t n = poly.size();
    std::vector<double> area(n);
    double largest = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3d a = pos[poly[(i + n - 1) % n]].cast<double>();
      const Vec3d b = pos[poly[i]].cast<double>();
      const Vec3d c = pos[poly[(i + 1) % n]].cast<double>();
      area[i] = (b - a).cross(c - a).dot(normal);
      largest = std::max(largest, area[i]);
    }
    // The smallest ear that is not flat (see triangulate_cell).
    std::size_t best = 0;
    bool found = false;
    for (std::size_t i = 0; i < n; ++i) {
      if (area[i] > 1e-9 * largest && (!found || area[i] < area[best])) {
        best = i;
        found = true;
      }
    }
    out.push_back({poly[(best + n - 1) % n], poly[best], poly[(best + 1) % n]});
    poly.erase(poly.begin() + static_cast<std::ptrdiff_t>(best));
  }
  out.push_back({poly[0], poly[1], poly[2]});
}

// Largest angle between the normals of the two faces across any of the given edges, degrees.
double max_angle_across(const TriMesh& m, const std::unordered_set<std::uint64_t>& edges) {
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> faces;
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    for (std::size_t i = 0; i < 3; ++i) {
      const std::uint64_t k = edge_key(m.faces[f][i], m.faces[f][(i + 1) % 3]);
      if (edges.count(k) != 0) faces[k].push_back(f);
    }
  }
  double worst = 0.0;
  for (const auto& [k, fs] : faces) {
    if (fs.size() != 2) continue;
    const Vec3d a = face_cross(m, fs[0]).normalized(), b = face_cross(m, fs[1]).normalized();
    worst = std::max(worst, std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / std::numbers::pi);
  }
  return worst;
}

std::unordered_set<std::uint64_t> loop_edges(const std::vector<std::uint32_t>& loop,
                                             std::uint32_t offset = 0) {
  std::unordered_set<std::uint64_t> e;
  for (std::size_t i = 0; i < loop.size(); ++i) {
    e.insert(edge_key(loop[i] + offset, loop[(i + 1) % loop.size()] + offset));
  }
  return e;
}

Vec3d vector_area(const TriMesh& m, const std::vector<std::uint32_t>& loop) {
  Vec3d a = Vec3d::Zero();
  for (std::size_t i = 0; i < loop.size(); ++i) {
    a += m.positions[loop[i]].cast<double>().cross(
        m.positions[loop[(i + 1) % loop.size()]].cast<double>());
  }
  return a;
}

// The band for `params`, the first one (of the sizes tried) that is an annulus and maps onto
// the strip without folding.
std::pair<Band, Strip> band_and_map(const TriMesh& mesh, const BoundaryLoop& loop,
                                    const FusionParams& params, const Axis& axis, double y_rim,
                                    double y_loop, const char* what) {
  const Links links = make_links(mesh);
  const std::vector<std::size_t> rings = ring_distance(links, mesh.vertex_count(), loop);
  std::vector<double> ring_d(rings.size());
  for (std::size_t i = 0; i < rings.size(); ++i) ring_d[i] = static_cast<double>(rings[i]);
  std::vector<std::pair<const std::vector<double>*, double>> tries;
  std::vector<double> length_d;
  if (params.band_width > 0.0) {
    length_d = edge_distance(mesh, links, loop);
    for (double f : {1.0, 0.75, 0.5, 0.25}) tries.emplace_back(&length_d, f * params.band_width);
    for (double k : {1.0, 2.0, 3.0}) tries.emplace_back(&ring_d, k);
  } else {
    const auto k = static_cast<double>(params.band_rings);
    for (double r = k; r >= 1.0; r -= 1.0) tries.emplace_back(&ring_d, r);
    for (double r = k + 1.0; r <= k + 3.0; r += 1.0) tries.emplace_back(&ring_d, r);
  }
  for (const auto& [d, limit] : tries) {
    std::optional<Band> band = make_band(mesh, links, loop, *d, limit, rings);
    if (!band) continue;
    std::optional<Strip> strip = map_band(mesh, *band, axis, y_rim, y_loop, what);
    if (strip) return {std::move(*band), std::move(*strip)};
  }
  throw FusionError(std::string("fuse: the ") + what +
                    ": no band next to its loop (of the widths tried) is an annulus that maps "
                    "onto a strip without folding: is the loop's neighbourhood pinched?");
}

// The seam's self-intersections into the report: Fc is the output's last fc_faces faces. Where
// some cross, the seam is repaired locally (untangle.hpp) with `rounds`, the flags following the
// vertices (the refill's own get 0), and what is left is reported.
void check_seam(FusionResult& r, int rounds) {
  const std::size_t nf = r.mesh.face_count();
  std::vector<std::uint32_t> seam;
  for (std::size_t f = nf - std::min(r.report.fc_faces, nf); f < nf; ++f) {
    seam.push_back(static_cast<std::uint32_t>(f));
  }
  const IntersectionReport x = self_intersections(r.mesh, seam);
  r.report.seam_intersections = x.pairs;
  r.report.seam_check_ms = x.ms;
  r.report.untangle.pairs_before = r.report.untangle.pairs_after = x.pairs;
  if (x.pairs == 0 || rounds <= 0) return;
  UntangleParams up;
  up.rounds = rounds;
  up.fill.max_loop_vertices = 8192;
  up.fill.refine = true;
  TriMesh mesh = r.mesh;
  UntangleReport u = untangle(mesh, {}, seam, up);
  if (u.rounds > 0) {
    // Faces keep their order and the refill comes last: the transition is still the last faces.
    std::vector<std::uint8_t> flags(mesh.vertex_count(), 0);
    for (std::size_t v = 0; v < u.vertex_map.size(); ++v) {
      if (u.vertex_map[v] != kNone) flags[u.vertex_map[v]] = r.flags[v];
    }
    const TopologyReport topo = check_topology(mesh);
    if (topo.clean() && topo.boundary_edges == 0 && topo.components == 1) {
      r.mesh = std::move(mesh);
      r.flags = std::move(flags);
      r.report.fc_faces = u.region_faces;
      r.report.output_vertices = r.mesh.vertex_count();
      r.report.output_faces = r.mesh.face_count();
      r.report.seam_intersections = u.pairs_after;
    } else {
      u.pairs_after = x.pairs;  // not kept
    }
  }
  u.vertex_map.clear();
  r.report.untangle = std::move(u);
}

double elapsed_ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Everything fuse() checks before it starts: the flags, the band's size, each input (check_input)
// and the loops facing each other.
void check_inputs(const TriMesh& head, const BoundaryLoop& head_loop, const TriMesh& body,
                  const BoundaryLoop& body_loop, const FusionParams& params,
                  std::span<const std::uint8_t> head_flags) {
  if (!head_flags.empty() && head_flags.size() != head.vertex_count()) {
    throw FusionError("fuse: " + std::to_string(head_flags.size()) + " head flags for " +
                      std::to_string(head.vertex_count()) + " head vertices");
  }
  if (params.band_width == 0.0 && params.band_rings < 1) {
    throw FusionError("fuse: band_rings = 0: must be at least 1 (or give a band_width)");
  }
  if (!(params.band_width >= 0.0)) throw FusionError("fuse: band_width must be >= 0");
  check_input(head, head_loop, "head");
  check_input(body, body_loop, "body");
  // The head's loop runs one way round seen from outside, the body's hole the other: facing
  // each other, their vector areas (of the head's reversed) point the same way.
  if (-vector_area(head, head_loop.vertices).dot(vector_area(body, body_loop.vertices)) <= 0.0) {
    throw FusionError(
        "fuse: the head's neck loop and the body's neck hole do not face each other (their "
        "rims wind the same way seen from the head): align the head first");
  }
}

// The strip's axis: through the body loop's centroid, along its normal.
Axis loop_axis(const TriMesh& body, const BoundaryLoop& body_loop) {
  const LoopShape shape = measure_loop(body, body_loop);
  Axis axis;
  axis.c = shape.centroid;
  axis.e1 = shape.normal.unitOrthogonal();
  axis.e2 = shape.normal.cross(axis.e1);
  return axis;
}

// The zipper's fusion in place of the FCF one, `e` saying why none of the bands mapped; its seam
// checked as fuse()'s own, its time from t0.
FusionResult fuse_by_zipper(const TriMesh& head, const BoundaryLoop& head_loop, const TriMesh& body,
                            const BoundaryLoop& body_loop, const FusionParams& params,
                            std::span<const std::uint8_t> head_flags, const FusionError& e,
                            std::chrono::steady_clock::time_point t0) {
  FusionResult z = fuse_zipper(head, head_loop, body, body_loop, head_flags);
  z.report.variant = params.variant;
  z.report.fallback += std::string("; because ") + e.what();
  check_seam(z, params.untangle_rounds);
  z.report.fuse_ms = elapsed_ms(t0);
  return z;
}

// What every attempt at the merge shares: the inputs, the head's band and its strip H1, the
// body's band (its strip H2 is the attempt's own).
struct Sides {
  const TriMesh& head;
  const TriMesh& body;
  const FusionParams& params;
  std::span<const std::uint8_t> head_flags;
  const Band& band1;
  const Strip& h1;
  const Band& band2;
};

// Step 3, the merge of the two strips: Hc, by the variant's method.
Hc merge_strips(const Strip& h1, const Strip& h2, FusionVariant variant) {
  Grid g1, g2;
  g1.build(h1);
  g2.build(h2);
  return variant == FusionVariant::kOriginal ? overlay(h1, h2, g1, g2) : seam_merge(h1, h2, g1, g2);
}

// Hc's vertices in the output: a vertex of H1 or H2 on its rim is the input's vertex there (the
// body's from `offset`); the others are appended, placed by eq. 6, with their flags. at[i] is
// the output vertex of hc.v[i] (kNone for a dead one); returns how many are dead.
std::size_t place_hc_vertices(const Hc& hc, const Strip& h1, const Strip& h2, std::uint32_t offset,
                              std::span<const std::uint8_t> head_flags,
                              std::vector<Vec3f>& positions, std::vector<std::uint8_t>& flags,
                              std::vector<std::uint32_t>& at, FusionReport& rep) {
  std::size_t dead = 0;
  for (std::size_t i = 0; i < hc.v.size(); ++i) {
    const HcVertex& x = hc.v[i];
    if (x.dead) {
      ++dead;
      continue;
    }
    if (x.kind == Kind::kH1) {
      ++rep.inherited_f1;
      if (h1.side[x.src] == 2) {
        at[i] = h1.global[x.src];
        continue;
      }
    } else if (x.kind == Kind::kH2) {
      ++rep.inherited_f2;
      if (h2.side[x.src] == 2) {
        at[i] = h2.global[x.src] + offset;
        continue;
      }
    } else {
      ++rep.vertices_added;
    }
    const double f = fusion_blend(1.0 - x.y);  // eq. 6, s = 1 - l / L
    at[i] = static_cast<std::uint32_t>(positions.size());
    positions.push_back((f * x.v1 + (1.0 - f) * x.v2).cast<float>());
    flags.push_back(x.kind == Kind::kH1 && !head_flags.empty() ? head_flags[h1.global[x.src]] : 0);
  }
  return dead;
}

// For each output rim edge, the points split onto it: (parameter from its smaller end, output
// vertex), sorted.
using Splits = std::unordered_map<std::uint64_t, std::vector<std::pair<double, std::uint32_t>>>;

// Crossings on A and B: the kept faces along them get those points on their rim edge.
Splits rim_splits(const Hc& hc, const Strip& h1, const Strip& h2,
                  const std::vector<std::uint32_t>& at, std::uint32_t offset) {
  Splits splits;
  for (std::size_t i = 0; i < hc.v.size(); ++i) {
    const HcVertex& x = hc.v[i];
    if (x.kind != Kind::kCross) continue;
    const auto [a, b] = h1.edges[x.e1];
    if (h1.side[a] == 2 && h1.side[b] == 2) {
      splits[edge_key(h1.global[a], h1.global[b])].emplace_back(
          h1.global[a] < h1.global[b] ? x.t1 : 1.0 - x.t1, at[i]);
    }
    const auto [c, d] = h2.edges[x.e2];
    if (h2.side[c] == 2 && h2.side[d] == 2) {
      // Its parameter along the H2 edge, from the 3D point.
      const Vec3d pc = h2.pos[c], pd = h2.pos[d];
      const double t = std::clamp((x.v2 - pc).dot(pd - pc) / (pd - pc).squaredNorm(), 0.0, 1.0);
      const std::uint32_t gc = h2.global[c] + offset, gd = h2.global[d] + offset;
      splits[edge_key(gc, gd)].emplace_back(gc < gd ? t : 1.0 - t, at[i]);
    }
  }
  for (auto& [k, v] : splits) std::sort(v.begin(), v.end());
  return splits;
}

// Face f's corners with the points split onto its edges between them, in order round it, into
// `poly`; false when no edge of f has any.
bool split_polygon(const Face& f, const Splits& splits, std::vector<std::uint32_t>& poly) {
  bool split = false;
  for (std::size_t i = 0; i < 3; ++i) {
    const std::uint32_t u = f[i], v = f[(i + 1) % 3];
    poly.push_back(u);
    const auto it = splits.find(edge_key(u, v));
    if (it == splits.end()) continue;
    split = true;
    if (u < v) {
      for (const auto& pt : it->second) poly.push_back(pt.second);
    } else {
      for (auto r = it->second.rbegin(); r != it->second.rend(); ++r) poly.push_back(r->second);
    }
  }
  return split;
}

// A side's kept faces (their vertices from `off` in the output) into out.faces; one with points
// split onto its edges is triangulated as the polygon they make.
void add_kept(const std::vector<Face>& faces, std::uint32_t off, const Splits& splits, TriMesh& out,
              FusionReport& rep) {
  for (Face f : faces) {
    for (std::uint32_t& v : f) v += off;
    std::vector<std::uint32_t> poly;
    if (!split_polygon(f, splits, poly)) {
      out.faces.push_back(f);
      continue;
    }
    ++rep.rim_faces_split;
    const Vec3d n = (out.positions[f[1]] - out.positions[f[0]])
                        .cast<double>()
                        .cross((out.positions[f[2]] - out.positions[f[0]]).cast<double>());
    triangulate_polygon(poly, out.positions, n, out.faces);
  }
}

// Hc's faces over the output's vertices, those that merged vertices collapse left out.
void add_hc_faces(const Hc& hc, const std::vector<std::uint32_t>& at, std::vector<Face>& faces) {
  for (const Face& f : hc.faces) {
    const Face g{at[f[0]], at[f[1]], at[f[2]]};
    if (g[0] == g[1] || g[1] == g[2] || g[0] == g[2]) continue;
    faces.push_back(g);
  }
}

// The largest angle across the inputs' rims, between each kept face and the band face.
double input_rim_angle(const TriMesh& head, const Band& band1, const TriMesh& body,
                       const Band& band2) {
  std::unordered_set<std::uint64_t> rim_in = loop_edges(band1.rim);
  const double head_angle = max_angle_across(head, rim_in);
  return std::max(head_angle, max_angle_across(body, loop_edges(band2.rim)));
}

// The flags following the vertices through old_to_new (remove_unreferenced_vertices').
std::vector<std::uint8_t> remap_flags(const std::vector<std::uint8_t>& flags,
                                      const std::vector<std::uint32_t>& old_to_new,
                                      std::size_t vertices) {
  std::vector<std::uint8_t> out(vertices, 0);
  for (std::size_t v = 0; v < old_to_new.size(); ++v) {
    if (old_to_new[v] != kNone) out[old_to_new[v]] = flags[v];
  }
  return out;
}

// The largest angle across the rims in the output: A and B, and the points split onto them (the
// input vertex old maps to old_to_new[old]; the body's from `offset`).
double output_rim_angle(const TriMesh& out, const std::vector<std::uint32_t>& old_to_new,
                        const Band& band1, const Band& band2, std::uint32_t offset,
                        const Splits& splits) {
  std::vector<std::uint8_t> rim(out.vertex_count(), 0);
  auto mark = [&](std::uint32_t old) {
    if (old_to_new[old] != kNone) rim[old_to_new[old]] = 1;
  };
  for (std::uint32_t v : band1.rim) mark(v);
  for (std::uint32_t v : band2.rim) mark(v + offset);
  for (const auto& [k, v] : splits) {
    for (const auto& pt : v) mark(pt.second);
  }
  std::unordered_set<std::uint64_t> edges;
  for (const Face& f : out.faces) {
    for (std::size_t i = 0; i < 3; ++i) {
      if (rim[f[i]] != 0 && rim[f[(i + 1) % 3]] != 0) edges.insert(edge_key(f[i], f[(i + 1) % 3]));
    }
  }
  return max_angle_across(out, edges);
}

// One merge of H1 with h2 and the output assembled from it; nullopt, with `failure` saying why,
// when the output is not closed, clean and in one piece.
std::optional<FusionResult> attempt(const Sides& s, const Strip& h2, std::string& failure) {
  const Strip& h1 = s.h1;
  const Hc hc = merge_strips(h1, h2, s.params.variant);

  // Output: the kept head, the kept body, then Fc's own vertices.
  FusionResult result;
  FusionReport& rep = result.report;
  rep.variant = s.params.variant;
  TriMesh& out = result.mesh;
  out.positions = s.head.positions;
  const auto offset = static_cast<std::uint32_t>(s.head.vertex_count());
  out.positions.insert(out.positions.end(), s.body.positions.begin(), s.body.positions.end());
  std::vector<std::uint8_t> flags(out.positions.size(), 0);
  if (!s.head_flags.empty()) std::copy(s.head_flags.begin(), s.head_flags.end(), flags.begin());
  std::vector<std::uint32_t> at(hc.v.size(), kNone);
  const std::size_t dead =
      place_hc_vertices(hc, h1, h2, offset, s.head_flags, out.positions, flags, at, rep);
  const Splits splits = rim_splits(hc, h1, h2, at, offset);
  add_kept(s.band1.kept, 0, splits, out, rep);
  add_kept(s.band2.kept, offset, splits, out, rep);
  const std::size_t fc_start = out.faces.size();
  add_hc_faces(hc, at, out.faces);

  // Table 1 and the rest of the report.
  rep.f1_vertices = h1.global.size();
  rep.f1_faces = h1.faces.size();
  rep.f2_vertices = h2.global.size();
  rep.f2_faces = h2.faces.size();
  rep.fc_vertices = hc.v.size() - dead;
  rep.fc_faces = out.faces.size() - fc_start;
  rep.head_rings = s.band1.rings;
  rep.body_rings = s.band2.rings;
  rep.input_rim_angle_deg = input_rim_angle(s.head, s.band1, s.body, s.band2);
  const std::vector<std::uint32_t> old_to_new = remove_unreferenced_vertices(out);
  result.flags = remap_flags(flags, old_to_new, out.vertex_count());
  rep.rim_angle_deg = output_rim_angle(out, old_to_new, s.band1, s.band2, offset, splits);
  rep.output_vertices = out.vertex_count();
  rep.output_faces = out.face_count();
  rep.vertex_change = static_cast<std::ptrdiff_t>(out.vertex_count()) -
                      static_cast<std::ptrdiff_t>(s.head.vertex_count() + s.body.vertex_count());

  const TopologyReport topo = check_topology(out);
  if (!topo.clean() || topo.boundary_edges != 0 || topo.components != 1) {
    failure = std::string("fuse: the fused mesh (") + to_string(s.params.variant) +
              ") is not closed, clean and in one piece: " + topo.summary();
    return std::nullopt;
  }
  return result;
}

// H1 and H2 in special position (a vertex of one exactly on an edge of the other, as with two
// regular meshes of the same symmetry) make cells the overlay cannot tell apart: then H2 is
// turned by a small fraction of a turn and the merge done again.
FusionResult merge_with_turns(const Sides& s, const Strip& h2_base) {
  std::string failure;
  std::optional<FusionResult> done;
  for (const double turn : {0.0, 1e-6, 3.1e-5, 7.3e-4}) {
    Strip h2t = h2_base;
    for (double& t : h2t.th) t += kTwoPi * turn;
    done = attempt(s, h2t, failure);
    if (done) break;
  }
  if (!done) throw FusionError(failure);
  return std::move(*done);
}

}  // namespace

std::vector<std::size_t> ring_distance(const TriMesh& mesh, const BoundaryLoop& loop) {
  return ring_distance(make_links(mesh), mesh.vertex_count(), loop);
}

const char* to_string(FusionVariant v) {
  return v == FusionVariant::kOriginal ? "original" : "improved";
}

FusionVariant parse_fusion_variant(const std::string& text) {
  if (text == "original") return FusionVariant::kOriginal;
  if (text == "improved") return FusionVariant::kImproved;
  throw FusionError("fuse: fusion variant \"" + text + "\": must be original or improved");
}

double fusion_blend(double s) {
  // de Boor's algorithm on the clamped knots (0, 0, 0, 0, 1/2, 1, 1, 1, 1).
  constexpr std::array<double, 9> knots{0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 1.0};
  constexpr std::array<double, 5> control{0.0, 0.0, 0.5, 1.0, 1.0};
  constexpr std::size_t p = 3;
  s = std::clamp(s, 0.0, 1.0);
  const std::size_t k = s < 0.5 ? 3 : 4;  // knots[k] <= s < knots[k + 1] (s = 1: the last span)
  std::array<double, 4> d{};
  for (std::size_t j = 0; j <= p; ++j) d[j] = control[j + k - p];
  for (std::size_t r = 1; r <= p; ++r) {
    for (std::size_t j = p; j >= r; --j) {
      const std::size_t i = j + k - p;
      const double alpha = (s - knots[i]) / (knots[i + 1 + p - r] - knots[i]);
      d[j] = (1.0 - alpha) * d[j - 1] + alpha * d[j];
    }
  }
  return d[p];
}

FusionResult fuse(const TriMesh& head, const BoundaryLoop& head_loop, const TriMesh& body,
                  const BoundaryLoop& body_loop, const FusionParams& params,
                  std::span<const std::uint8_t> head_flags) {
  const auto t0 = std::chrono::steady_clock::now();
  check_inputs(head, head_loop, body, body_loop, params, head_flags);
  const Axis axis = loop_axis(body, body_loop);

  std::optional<std::pair<Band, Strip>> side1, side2;
  try {
    side1 = band_and_map(head, head_loop, params, axis, 0.0, 1.0 + kOverlap, "head");
    side2 = band_and_map(body, body_loop, params, axis, 1.0, -kOverlap, "body");
  } catch (const FusionError& e) {
    // No band maps (a neck loop that runs round holes, a pinched rim): the zipper, which needs
    // none.
    return fuse_by_zipper(head, head_loop, body, body_loop, params, head_flags, e, t0);
  }
  const Band& band1 = side1->first;
  const Strip& h1 = side1->second;
  const Band& band2 = side2->first;
  const Strip& h2_base = side2->second;
  if (h1.sigma != h2_base.sigma) {
    throw FusionError(
        "fuse: the head's band and the body's band map onto the strip with opposite "
        "orientations (the loops do not face each other): align the head first");
  }
  FusionResult result =
      merge_with_turns(Sides{head, body, params, head_flags, band1, h1, band2}, h2_base);
  check_seam(result, params.untangle_rounds);
  FusionReport& rep = result.report;
  rep.fuse_ms = elapsed_ms(t0);
  return result;
}

}  // namespace booth::core
