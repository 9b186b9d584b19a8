// SPDX-License-Identifier: Apache-2.0
#include "booth/core/simplify.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "params.hpp"
#include "quadric.hpp"

// A lean halfedge collapse on flat arrays. Why not OpenMesh's own collapse: its property system,
// status flags and garbage collection cost about 40x the budget the booth has for a scan (the team
// measured ~35,000 faces/s for an OpenMesh decimater module with this cost). The mesh here is a
// face array whose halfedge h = 3f + i runs from F[h] to F[next(h)], plus a twin array; it is the
// same halfedge structure OpenMesh uses, without the generality. OpenMesh stays the booth's I/O and
// the reference in the benchmark.

namespace booth::core {
namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

inline std::uint32_t next_he(std::uint32_t h) {
  return (h % 3 == 2) ? h - 2 : h + 1;
}
inline std::uint32_t prev_he(std::uint32_t h) {
  return (h % 3 == 0) ? h + 2 : h - 1;
}

// One heap item per live edge, named by its canonical halfedge (the smaller id of its pair).
struct HeapItem {
  float cost;
  std::uint32_t edge;
};

// Min-heap order with a total tie-break, so equal costs pop in the same order on every run.
inline bool before(const HeapItem& a, const HeapItem& b) {
  return a.cost < b.cost || (a.cost == b.cost && a.edge < b.edge);
}

// splitmix64: Algorithm 1's rand(), as a pure function of (seed, edge), in [0, 1).
inline double edge_rand(std::uint64_t seed, std::uint32_t a, std::uint32_t b) {
  if (a > b) std::swap(a, b);
  std::uint64_t z = seed ^ ((static_cast<std::uint64_t>(a) << 32) | b);
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

// A face's unit normal (zero for a degenerate face) and twice its area, side by side: the direction
// cost reads both for every face of a fan.
struct FaceGeom {
  Vec3d n;
  double a2;
};

using simplify_parts::Quadric;

class Simplifier {
 public:
  Simplifier(TriMesh& mesh, const SimplifyParams& params) : mesh_(mesh), params_(params) {}

  SimplifyReport run();

 private:
  // --- topology helpers -----------------------------------------------------------------------
  [[nodiscard]] std::uint32_t origin(std::uint32_t h) const { return f_[h]; }
  [[nodiscard]] std::uint32_t target(std::uint32_t h) const { return f_[next_he(h)]; }
  [[nodiscard]] bool boundary_vertex(std::uint32_t v) const { return twin_[vout_[v]] == kNone; }
  [[nodiscard]] std::uint32_t canonical(std::uint32_t h) const {
    const std::uint32_t t = twin_[h];
    return (t == kNone || h < t) ? h : t;
  }
  // An edge's cost is current when neither endpoint changed after it was costed.
  [[nodiscard]] bool current(std::uint32_t e) const {
    return edge_time_[e] >= changed_[origin(e)] && edge_time_[e] >= changed_[target(e)];
  }

  // Calls fn(h) for every outgoing halfedge of v, counter-clockwise, starting at vout_[v] (for a
  // boundary vertex, the one with no twin, so the walk covers the whole fan).
  template <class Fn>
  void for_each_out(std::uint32_t v, Fn&& fn) const {
    const std::uint32_t h0 = vout_[v];
    std::uint32_t h = h0;
    do {
      fn(h);
      h = twin_[prev_he(h)];
    } while (h != kNone && h != h0);
  }

  // Calls fn(w) for every neighbour w of v.
  template <class Fn>
  void for_each_neighbour(std::uint32_t v, Fn&& fn) const {
    const std::uint32_t h0 = vout_[v];
    std::uint32_t h = h0;
    while (true) {
      fn(target(h));
      const std::uint32_t p = prev_he(h);
      const std::uint32_t t = twin_[p];
      if (t == kNone) {  // boundary: the last neighbour is the far end of the incoming border edge
        fn(origin(p));
        return;
      }
      if (t == h0) return;
      h = t;
    }
  }

  // Calls fn(h) with one halfedge of every edge at v: the outgoing ones, and for a border vertex
  // also the incoming border halfedge.
  template <class Fn>
  void for_each_edge(std::uint32_t v, Fn&& fn) const {
    const std::uint32_t h0 = vout_[v];
    std::uint32_t h = h0;
    while (true) {
      fn(h);
      const std::uint32_t p = prev_he(h);
      const std::uint32_t t = twin_[p];
      if (t == kNone) {
        fn(p);
        return;
      }
      if (t == h0) return;
      h = t;
    }
  }

  [[nodiscard]] const Vec3d& pos(std::uint32_t v) const { return p_[v]; }
  [[nodiscard]] Vec3d cross_of_face(std::uint32_t f) const {
    const Vec3d a = pos(f_[3 * f]);
    return (pos(f_[3 * f + 1]) - a).cross(pos(f_[3 * f + 2]) - a);
  }
  // Caches face f's unit normal and twice its area.
  void refresh_face(std::uint32_t f) {
    const Vec3d c = cross_of_face(f);
    const double len = c.norm();
    fg_[f].a2 = len;
    fg_[f].n = len > 0.0 ? Vec3d(c / len) : Vec3d::Zero();
  }

  // --- costs ----------------------------------------------------------------------------------
  // Geometric cost of u -> v (Ec + Es + Eb, see the header), or +inf when the collapse is illegal
  // for reasons other than the link condition (checked when the edge is about to be collapsed).
  // `bound`: the caller only needs the cost when it is below this (the other direction's); once
  // the partial sum (every term is >= 0) exceeds it, +inf is returned without the rest of the fan.
  [[nodiscard]] double direction_cost(std::uint32_t u, std::uint32_t v, std::uint32_t huv,
                                      std::uint32_t hvu, double ec, double bound) const;
  // Es of u's fan (the faces other than fl and fr) with u moved to `to`, added to `es`; false
  // when a face would degenerate or turn too far, or once `es` passes `es_limit`.
  [[nodiscard]] bool fan_cost(std::uint32_t u, const Vec3d& to, std::uint32_t fl, std::uint32_t fr,
                              double es_limit, double& es) const;
  // Placement::kCandidates: the point both ends of the interior edge (x, y) would move to (the
  // quadric minimiser near the midpoint, rounded to float, within one edge length of it), or
  // false when there is none.
  [[nodiscard]] bool edge_point(std::uint32_t x, std::uint32_t y, Vec3d& out) const;
  // The Es above which a collapse whose other terms (curvature, colour) sum to `fixed` surely
  // costs more than `bound`.
  [[nodiscard]] double es_limit_below(double bound, double fixed) const {
    return (bound * (1.0 + 1e-9) + 1e-12 - fixed) / inv_area0_;
  }
  // The colour term of removing u toward v (SimplifyParams::colours), 0 without colours.
  [[nodiscard]] double colour_cost(std::uint32_t u, std::uint32_t v) const;
  [[nodiscard]] double curvature_cost(std::uint32_t huv, std::uint32_t hvu) const;
  // Costs the edge of halfedge h both ways: sets the edge's direction and time and returns the
  // cheaper legal direction's cost (+inf when neither is legal). `geometric` gets the cost before
  // Algorithm 1's preserved-region rule.
  double cost_edge(std::uint32_t h, double* geometric = nullptr);
  [[nodiscard]] bool link_ok(std::uint32_t u, std::uint32_t v, std::uint32_t huv,
                             std::uint32_t hvu);

  // The indexed binary heap over edges.
  void heap_set(std::uint32_t e, double cost);  // insert or re-key; +inf removes
  void heap_remove(std::uint32_t e);
  void sift_up(std::size_t i);
  void sift_down(std::size_t i);
  void heap_place(std::size_t i, const HeapItem& item) {
    heap_[i] = item;
    heap_pos_[item.edge] = static_cast<std::uint32_t>(i);
  }
  void collapse(std::uint32_t u, std::uint32_t v, std::uint32_t huv, std::uint32_t hvu);
  void fix_vout(std::uint32_t w, std::uint32_t c0, std::uint32_t c1, std::uint32_t c2);
  void try_place(std::uint32_t v);

  void build();
  // One collapse of edge e in its chosen direction (link condition checked): the kept vertex, or
  // kNone when the collapse is illegal.
  std::uint32_t collapse_edge(std::uint32_t e, double cost, SimplifyReport& r);
  void mark_changed(std::uint32_t w);
  void run_greedy(std::size_t target_count, SimplifyReport& r);
  void run_batched(std::size_t target_count, SimplifyReport& r);
  // The mesh made of the surviving vertices in their original order and the surviving faces in
  // theirs; the report's output counts and preserved vertices kept.
  void write_back(SimplifyReport& r);
  // Order::kBatched: a pass goes on up to this many times the cost of the candidate as far down
  // the sorted list as faces are still to be removed (bench_simplify chose it, see simplify.hpp).
  static constexpr float kPassSlack = 1.5f;

  TriMesh& mesh_;
  const SimplifyParams& params_;

  std::vector<Vec3d> p_;  // the input's float positions, held in double for the arithmetic
  std::vector<std::uint32_t> f_;
  std::vector<std::uint32_t> twin_;
  std::vector<std::uint32_t> vout_;
  std::vector<std::uint32_t> changed_;    // collapse count when the vertex's neighbourhood changed
  std::vector<std::uint32_t> edge_time_;  // per canonical halfedge: collapse count when costed
  std::vector<double> dir_cost_;  // per halfedge h: the cost of removing origin(h) toward target(h)
  std::vector<std::uint8_t> edge_flip_;  // per canonical halfedge: 1 = remove target, not origin;
                                         // 2 = both to the edge's point (kCandidates)
  std::vector<std::uint32_t> heap_pos_;  // per canonical halfedge: index in heap_ or kNone
  std::vector<std::uint32_t> stamp_;
  std::vector<std::uint8_t> vertex_alive_;
  std::vector<std::uint8_t> face_alive_;
  std::vector<Quadric> q_;
  std::vector<FaceGeom> fg_;  // per face: unit normal and twice the area
  std::vector<HeapItem> heap_;
  std::vector<HeapItem> recost_;             // batched: the edges re-costed after a pass
  std::vector<std::uint32_t> touched_;       // batched: vertices changed in this pass
  std::vector<std::uint32_t> touched_pass_;  // batched: per vertex, the pass that last touched it
  std::uint32_t pass_ = 0;
  std::uint32_t stamp_now_ = 0;
  std::uint32_t clock_ = 0;
  double inv_area0_ = 1.0;
  std::vector<Vec3f> lab_;  // per vertex: its colour in CIELAB, when colours are weighed
  double cos_max_ = 0.5;
  double mean_cost_ = 0.0;
  bool use_mask_ = false;
  std::size_t alive_faces_ = 0;
};

}  // namespace

std::size_t working_set_bytes(std::size_t vertices, std::size_t faces) {
  // per vertex: position (double), vout, changed, stamp, alive, quadric (counted even without
  // placement), the batched order's touched list and pass stamp (counted for both orders), and
  // the colour in CIELAB (counted even without colours)
  return vertices * (sizeof(Vec3d) + 5 * sizeof(std::uint32_t) + sizeof(std::uint8_t) +
                     sizeof(Quadric) + sizeof(Vec3f)) +
         // per face: corners, twins, alive, cached normal and twice the area
         faces * (6 * sizeof(std::uint32_t) + sizeof(std::uint8_t) + sizeof(FaceGeom)) +
         // per halfedge: edge time, direction, heap position, the cached direction cost; the heap
         // (or the batched order's sorted list) and the batched re-cost list hold at most one item
         // per edge (3F/2 for a closed mesh, at most 3F)
         faces * 3 *
             (2 * sizeof(std::uint32_t) + sizeof(std::uint8_t) + sizeof(double) +
              2 * sizeof(HeapItem)) +
         // setup only: the per-vertex outgoing-halfedge lists (and their targets) used to pair
         // twins
         (vertices + 1 + 6 * faces) * sizeof(std::uint32_t);
}

namespace {

void Simplifier::build() {
  const std::size_t nv = mesh_.positions.size();
  const std::size_t nf = mesh_.faces.size();
  p_.resize(nv);
  for (std::size_t v = 0; v < nv; ++v) p_[v] = mesh_.positions[v].cast<double>();
  f_.resize(3 * nf);
  fg_.resize(nf);
  double area_sum = 0.0;
  for (std::size_t f = 0; f < nf; ++f) {
    const Face& t = mesh_.faces[f];
    for (int i = 0; i < 3; ++i) {
      if (t[i] >= nv) {
        throw std::invalid_argument("simplify: face " + std::to_string(f) + " references vertex " +
                                    std::to_string(t[i]) + ", but the mesh has " +
                                    std::to_string(nv) + " vertices");
      }
      f_[3 * f + i] = t[i];
    }
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      throw std::invalid_argument(
          "simplify: face " + std::to_string(f) +
          " is degenerate (repeats a vertex); repair it first (`booth clean`)");
    }
    refresh_face(static_cast<std::uint32_t>(f));
    area_sum += 0.5 * fg_[f].a2;
  }
  const double area0 = area_sum / static_cast<double>(nf);
  if (!(area0 > 0.0) || !std::isfinite(area0)) {
    throw std::invalid_argument("simplify: the mesh has zero or non-finite surface area");
  }
  inv_area0_ = 1.0 / area0;

  // Outgoing halfedges per vertex (counting sort), then twins by looking for y->x among y's list.
  std::vector<std::uint32_t> start(nv + 1, 0), out(3 * nf);
  for (std::size_t h = 0; h < 3 * nf; ++h) ++start[f_[h] + 1];
  for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t h = 0; h < 3 * nf; ++h) out[fill[f_[h]]++] = static_cast<std::uint32_t>(h);
  }
  // The targets of each vertex's outgoing halfedges side by side, so the scans below read one
  // small array each instead of two halfedge lookups per entry.
  std::vector<std::uint32_t> out_target(3 * nf);
  for (std::size_t k = 0; k < 3 * nf; ++k) out_target[k] = target(out[k]);
  twin_.assign(3 * nf, kNone);
  for (std::uint32_t h = 0; h < 3 * nf; ++h) {
    const std::uint32_t a = f_[h], b = f_[next_he(h)];
    std::uint32_t same = 0, found = kNone;
    for (std::uint32_t k = start[a]; k < start[a + 1]; ++k) same += (out_target[k] == b);
    for (std::uint32_t k = start[b]; k < start[b + 1]; ++k) {
      if (out_target[k] == a) {
        if (found != kNone) same = 2;
        found = out[k];
      }
    }
    if (same > 1) {
      throw std::invalid_argument("simplify: edge (" + std::to_string(a) + ", " +
                                  std::to_string(b) +
                                  ") has more than two faces or inconsistently oriented faces; "
                                  "repair it first (`booth clean`)");
    }
    twin_[h] = found;
  }
  for (std::uint32_t f = 0; f < nf; ++f) {
    const std::uint32_t t0 = twin_[3 * f], t1 = twin_[3 * f + 1];
    if (t0 != kNone && t1 != kNone && t0 / 3 == t1 / 3) {
      throw std::invalid_argument("simplify: face " + std::to_string(f) +
                                  " has a duplicate (the same three vertices); repair it first "
                                  "(`booth clean`)");
    }
  }

  vout_.assign(nv, kNone);
  vertex_alive_.assign(nv, 0);
  for (std::uint32_t v = 0; v < nv; ++v) {
    if (start[v] == start[v + 1]) continue;  // unreferenced: dropped from the output
    vertex_alive_[v] = 1;
    std::uint32_t chosen = out[start[v]], borders = 0;
    for (std::uint32_t k = start[v]; k < start[v + 1]; ++k) {
      if (twin_[out[k]] == kNone) {
        chosen = out[k];
        ++borders;
      }
    }
    vout_[v] = chosen;
    std::uint32_t walked = 0;
    for_each_out(v, [&](std::uint32_t) { ++walked; });
    if (borders > 1 || walked != start[v + 1] - start[v]) {
      throw std::invalid_argument("simplify: vertex " + std::to_string(v) +
                                  " is non-manifold (its faces form more than one fan); repair "
                                  "it first (`booth clean`)");
    }
  }
  changed_.assign(nv, 0);
  edge_time_.assign(3 * nf, 0);
  dir_cost_.assign(3 * nf, kNaN);
  edge_flip_.assign(3 * nf, 0);
  heap_pos_.assign(3 * nf, kNone);
  stamp_.assign(nv, 0);
  face_alive_.assign(nf, 1);
  alive_faces_ = nf;

  if (params_.placement != Placement::kHalfedge) {
    q_.assign(nv, Quadric{});
    for (std::uint32_t f = 0; f < nf; ++f) {
      const Vec3d c = cross_of_face(f);
      const double len = c.norm();
      if (len <= 0.0) continue;
      const Vec3d n = c / len;
      const double d = -n.dot(pos(f_[3 * f]));
      for (int i = 0; i < 3; ++i) q_[f_[3 * f + i]].add_plane(n, d, 0.5 * len);
    }
  }
  heap_.reserve(3 * nf);
  if (params_.order == Order::kBatched) {
    recost_.reserve(3 * nf);
    touched_.reserve(nv);
    touched_pass_.assign(nv, 0);
  }
}

double Simplifier::curvature_cost(std::uint32_t huv, std::uint32_t hvu) const {
  // Equation 2: (l/h1 + l/h2)(1 - n1.n2), with l/h_i = l^2 / |c_i| (|c_i| = twice face i's area).
  if (huv == kNone || hvu == kNone) return 0.0;  // a border edge has no dihedral angle
  const std::uint32_t f1 = huv / 3, f2 = hvu / 3;
  const double n1 = fg_[f1].a2, n2 = fg_[f2].a2;
  if (n1 <= 0.0 || n2 <= 0.0) return 1e6;
  const double l2 = (pos(origin(huv)) - pos(target(huv))).squaredNorm();
  const double beta = std::min(l2 / n1 + l2 / n2, 1e6);
  return beta * std::max(0.0, 1.0 - fg_[f1].n.dot(fg_[f2].n));
}

// Inlined into its callers on purpose: as a call the halfedge collapse took 5% more instructions
// (callgrind, the head scan at 90%: 937 M against 880 M in the direction costs).
[[gnu::always_inline]] inline bool Simplifier::fan_cost(std::uint32_t u, const Vec3d& to,
                                                        std::uint32_t fl, std::uint32_t fr,
                                                        double es_limit, double& es) const {
  // The hot loop of the whole simplifier: one pass over u's fan, each ring vertex loaded once
  // (face (u, p, q) is followed by face (u, q, q')), positions already in double.
  const std::uint32_t h0 = vout_[u];
  std::uint32_t h = h0;
  Vec3d dp = p_[f_[next_he(h)]] - to;
  double dp2 = dp.squaredNorm();
  do {
    const std::uint32_t f = h / 3;
    const std::uint32_t hp = (h - 3 * f == 0) ? h + 2 : h - 1;
    const Vec3d dq = p_[f_[hp]] - to;
    const double dq2 = dq.squaredNorm();
    if (f != fl && f != fr) {
      // Face (u, p, q) becomes (to, p, q).
      const Vec3d c_new = dp.cross(dq);
      const double ln = c_new.norm();
      if (!(ln > 1e-10 * (dp2 + dq2))) return false;  // degenerate
      const FaceGeom& g = fg_[f];
      const double lo = g.a2;
      const double cosang = lo > 0.0 ? g.n.dot(c_new) / ln : 1.0;
      if (cosang < cos_max_) return false;  // the face would turn too far, or flip
      // Equations 3-4: Q_t = (A_t + A_T)/2 * (1 - n_t.n_T), with A = |c|/2.
      es += 0.25 * (lo + ln) * (1.0 - cosang);
      if (es > es_limit) return false;
    }
    dp = dq;
    dp2 = dq2;
    h = twin_[hp];
  } while (h != kNone && h != h0);
  return true;
}

bool Simplifier::edge_point(std::uint32_t x, std::uint32_t y, Vec3d& out) const {
  Quadric q = q_[x];
  q.add(q_[y]);
  const Vec3d mid = 0.5 * (pos(x) + pos(y));
  if (!q.minimiser_near(mid, out)) return false;
  out = out.cast<float>().cast<double>();  // the position the output will have
  return (out - mid).squaredNorm() <= (pos(x) - pos(y)).squaredNorm();
}

double Simplifier::direction_cost(std::uint32_t u, std::uint32_t v, std::uint32_t huv,
                                  std::uint32_t hvu, double ec, double bound) const {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (!params_.locked.empty() && params_.locked[u] != 0) return kInf;
  const bool border_edge = (huv == kNone || hvu == kNone);
  // A border vertex leaves only along the border: over an interior edge it would pull the border
  // inwards. (An interior edge joining two border vertices is refused in cost_edge.)
  if (!border_edge && boundary_vertex(u)) return kInf;

  const Vec3d& pv = p_[v];
  double es = 0.0;
  const double fixed = params_.curvature_weight * ec + colour_cost(u, v);
  // The early exit, in units of Es: with a margin far above the rounding of the terms (each about
  // 1e-16 of a face area, and 1 - cos can round a hair below 0), so that a direction is cut off
  // only when its full cost is surely above the bound and the choice is the one the full sums make.
  const double es_limit = es_limit_below(bound, fixed);
  const std::uint32_t fl = huv == kNone ? kNone : huv / 3;
  const std::uint32_t fr = hvu == kNone ? kNone : hvu / 3;
  // Dearer than the other direction once es passes the limit (Eb only adds).
  if (!fan_cost(u, pv, fl, fr, es_limit, es)) return kInf;
  double eb = 0.0;
  if (border_edge) {
    // The area of the triangle (w, u, v) that the border outline loses (w: u's other border
    // neighbour).
    const std::uint32_t hb = vout_[u];  // u -> w1 (border halfedge)
    std::uint32_t w = target(hb);
    if (w == v) {
      std::uint32_t hw = hb;
      while (twin_[prev_he(hw)] != kNone) hw = twin_[prev_he(hw)];
      w = origin(prev_he(hw));
    }
    eb = 0.5 * (pos(u) - pos(w)).cross(pv - pos(w)).norm();
  }
  return fixed + (es + eb) * inv_area0_;
}

double Simplifier::colour_cost(std::uint32_t u, std::uint32_t v) const {
  if (lab_.empty()) return 0.0;
  constexpr double kScale = 10.0;  // dE76 of a difference plain at arm's length
  const double d2 = static_cast<double>((lab_[u] - lab_[v]).squaredNorm()) / (kScale * kScale);
  if (d2 == 0.0) return 0.0;
  // u's share of its fan: a third of the faces' area (fg_ holds twice each face's area).
  double a2 = 0.0;
  const std::uint32_t h0 = vout_[u];
  std::uint32_t h = h0;
  do {
    const std::uint32_t f = h / 3;
    a2 += fg_[f].a2;
    const std::uint32_t hp = (h - 3 * f == 0) ? h + 2 : h - 1;
    h = twin_[hp];
  } while (h != kNone && h != h0);
  return params_.colour_weight * (a2 / 6.0) * inv_area0_ * d2;
}

double Simplifier::cost_edge(std::uint32_t h, double* geometric) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const std::uint32_t e = canonical(h);
  const std::uint32_t x = origin(e), y = target(e);
  const std::uint32_t hxy = e, hyx = twin_[e];
  const std::uint32_t costed = edge_time_[e];
  edge_time_[e] = clock_;
  if (geometric != nullptr) *geometric = kInf;
  if (hyx != kNone && boundary_vertex(x) && boundary_vertex(y)) {
    dir_cost_[hxy] = dir_cost_[hyx] = kNaN;
    return kInf;
  }
  // A direction's cost depends on its removed vertex's fan alone (and the kept vertex's
  // position, which moves only with placement, when every neighbour is marked): while that
  // vertex is unchanged since the edge was last costed, the cached value is exact. NaN: unknown
  // (never computed, or cut off by the other direction's bound). A border edge has one halfedge,
  // so its costs are not cached.
  const bool interior = hyx != kNone;
  const bool have_xy = interior && changed_[x] <= costed && !std::isnan(dir_cost_[hxy]);
  const bool have_yx = interior && changed_[y] <= costed && !std::isnan(dir_cost_[hyx]);
  const double ec = curvature_cost(hxy, hyx);
  double cxy = 0.0, cyx = 0.0;
  if (have_yx && !have_xy) {
    cyx = dir_cost_[hyx];
    cxy = direction_cost(x, y, hxy, hyx, ec, cyx);
    dir_cost_[hxy] = (std::isfinite(cxy) || !std::isfinite(cyx)) ? cxy : kNaN;
  } else {
    cxy = have_xy ? dir_cost_[hxy] : direction_cost(x, y, hxy, hyx, ec, kInf);
    // Only needed when cheaper than x -> y: a tie (cxy == cyx) is still computed in full.
    cyx = have_yx ? dir_cost_[hyx] : direction_cost(y, x, hyx, hxy, ec, cxy);
    if (interior) {
      dir_cost_[hxy] = cxy;
      if (!have_yx) dir_cost_[hyx] = (std::isfinite(cyx) || !std::isfinite(cxy)) ? cyx : kNaN;
    }
  }
  // The cheaper direction; a tie removes the higher index, for a fixed order.
  const bool forward = cxy < cyx || (cxy == cyx && x > y);
  edge_flip_[e] = forward ? 0 : 1;
  double cost = forward ? cxy : cyx;
  if (params_.placement == Placement::kCandidates && lab_.empty() && hyx != kNone &&
      !boundary_vertex(x) && !boundary_vertex(y) &&
      (params_.locked.empty() || (params_.locked[x] == 0 && params_.locked[y] == 0))) {
    // The third candidate: both ends move to the edge's point; its Es is over both fans.
    Vec3d p;
    if (edge_point(x, y, p)) {
      const double es_limit =
          es_limit_below(cost, params_.curvature_weight * ec);  // +inf for an +inf cost
      double es = 0.0;
      if (fan_cost(x, p, hxy / 3, hyx / 3, es_limit, es) &&
          fan_cost(y, p, hxy / 3, hyx / 3, es_limit, es)) {
        const double cp = params_.curvature_weight * ec + es * inv_area0_;
        if (cp < cost) {
          cost = cp;
          edge_flip_[e] = 2;
        }
      }
    }
  }
  if (!std::isfinite(cost)) return kInf;
  if (geometric != nullptr) *geometric = cost;
  if (use_mask_) {
    const float ax = params_.preserve[x], ay = params_.preserve[y];
    if (ax >= 0.0f || ay >= 0.0f) {
      // Algorithm 1, step 4: (rand() + a) * Ebar for an edge of a preserved region, plus the
      // edge's own cost weighted by (1 + a)^2. The paper's term alone makes every preserved edge
      // equally dear, so once the other edges cost more than a * Ebar (past about 90% on the head
      // scan) the region collapsed in random order and lost its shape entirely (the benchmark
      // measured 106 times the unmasked RMS inside the mask at 95%). Keeping the geometric term
      // makes the region simplify in cost order; the cost grows like the square of the surface
      // deviation (Es ~ area * angle ~ d^2), so (1 + a)^2 keeps about (1 + a) times less deviation
      // there (with (1 + a) alone the bench measured 0.37 of the unmasked mask RMS at 95%).
      const double a = static_cast<double>(std::max(ax, ay));
      cost = (edge_rand(params_.seed, x, y) + a) * mean_cost_ + (1.0 + a) * (1.0 + a) * cost;
    }
  }
  return cost;
}

bool Simplifier::link_ok(std::uint32_t u, std::uint32_t v, std::uint32_t huv, std::uint32_t hvu) {
  // Link condition: the common neighbours of u and v are exactly the vertices opposite the edge.
  const std::uint32_t a = huv == kNone ? kNone : origin(prev_he(huv));
  const std::uint32_t b = hvu == kNone ? kNone : origin(prev_he(hvu));
  // A face whose two other edges are both border edges would leave its third vertex dangling.
  if (huv != kNone && twin_[next_he(huv)] == kNone && twin_[prev_he(huv)] == kNone) return false;
  if (hvu != kNone && twin_[next_he(hvu)] == kNone && twin_[prev_he(hvu)] == kNone) return false;
  ++stamp_now_;
  std::uint32_t valence_u = 0;
  for_each_neighbour(u, [&](std::uint32_t w) {
    stamp_[w] = stamp_now_;
    ++valence_u;
  });
  bool ok = true;
  std::uint32_t valence_v = 0;
  for_each_neighbour(v, [&](std::uint32_t w) {
    ++valence_v;
    if (stamp_[w] == stamp_now_ && w != a && w != b) ok = false;
  });
  // A closed tetrahedron cannot lose a vertex and stay a surface.
  if (valence_u == 3 && valence_v == 3 && huv != kNone && hvu != kNone) ok = false;
  return ok;
}

void Simplifier::sift_up(std::size_t i) {
  const HeapItem item = heap_[i];
  while (i > 0) {
    const std::size_t parent = (i - 1) / 2;
    if (!before(item, heap_[parent])) break;
    heap_place(i, heap_[parent]);
    i = parent;
  }
  heap_place(i, item);
}

void Simplifier::sift_down(std::size_t i) {
  const HeapItem item = heap_[i];
  const std::size_t n = heap_.size();
  while (true) {
    std::size_t child = 2 * i + 1;
    if (child >= n) break;
    if (child + 1 < n && before(heap_[child + 1], heap_[child])) ++child;
    if (!before(heap_[child], item)) break;
    heap_place(i, heap_[child]);
    i = child;
  }
  heap_place(i, item);
}

void Simplifier::heap_remove(std::uint32_t e) {
  const std::uint32_t i = heap_pos_[e];
  if (i == kNone) return;
  heap_pos_[e] = kNone;
  const HeapItem last = heap_.back();
  heap_.pop_back();
  if (i == heap_.size()) return;
  heap_place(i, last);
  sift_up(i);
  sift_down(heap_pos_[last.edge]);
}

void Simplifier::heap_set(std::uint32_t e, double cost) {
  if (!std::isfinite(cost)) {
    heap_remove(e);
    return;
  }
  const HeapItem item{static_cast<float>(cost), e};
  const std::uint32_t i = heap_pos_[e];
  if (i == kNone) {
    heap_.push_back(item);  // never reallocates: capacity is one slot per halfedge
    heap_pos_[e] = static_cast<std::uint32_t>(heap_.size() - 1);
    sift_up(heap_.size() - 1);
    return;
  }
  heap_[i] = item;
  sift_up(i);
  sift_down(heap_pos_[e]);
}

void Simplifier::fix_vout(std::uint32_t w, std::uint32_t c0, std::uint32_t c1, std::uint32_t c2) {
  std::uint32_t h = kNone;
  for (std::uint32_t c : {c0, c1, c2, vout_[w]}) {
    if (c != kNone && face_alive_[c / 3] && origin(c) == w) {
      h = c;
      break;
    }
  }
  vout_[w] = h;
  if (h == kNone) return;
  // Keep the invariant: a border vertex's vout has no twin. Turn clockwise to find it.
  const std::uint32_t h0 = h;
  while (twin_[h] != kNone) {
    h = next_he(twin_[h]);
    if (h == h0) break;
  }
  vout_[w] = h;
}

void Simplifier::collapse(std::uint32_t u, std::uint32_t v, std::uint32_t huv, std::uint32_t hvu) {
  // The edge itself and the four edges of its faces that merge pairwise leave the heap; the merged
  // edges come back when v's edges are re-costed.
  for (std::uint32_t h : {huv, hvu}) {
    if (h == kNone || params_.order == Order::kBatched) continue;  // batched: dropped per pass
    heap_remove(canonical(h));
    heap_remove(canonical(next_he(h)));
    heap_remove(canonical(prev_he(h)));
  }
  // Every halfedge leaving u now leaves v (halfedges into u end at v through next()).
  for_each_out(u, [&](std::uint32_t h) {
    f_[h] = v;
    refresh_face(h / 3);  // its other corners are not u's: the face is final (or about to die)
  });
  std::uint32_t a = kNone, b = kNone, ca0 = kNone, ca1 = kNone, cb0 = kNone, cb1 = kNone;
  std::uint32_t cv0 = kNone, cv1 = kNone;
  auto glue = [&](std::uint32_t x, std::uint32_t y) {
    if (x != kNone) twin_[x] = y;
    if (y != kNone) twin_[y] = x;
  };
  if (huv != kNone) {
    const std::uint32_t x = twin_[next_he(huv)];  // a -> v
    const std::uint32_t y = twin_[prev_he(huv)];  // u -> a, now v -> a
    a = origin(prev_he(huv));
    glue(x, y);
    face_alive_[huv / 3] = 0;
    --alive_faces_;
    ca0 = x;
    ca1 = y == kNone ? kNone : next_he(y);
    cv0 = y;
    cv1 = x == kNone ? kNone : next_he(x);
  }
  if (hvu != kNone) {
    const std::uint32_t x = twin_[next_he(hvu)];  // b -> u, now b -> v
    const std::uint32_t y = twin_[prev_he(hvu)];  // v -> b
    b = origin(prev_he(hvu));
    glue(x, y);
    face_alive_[hvu / 3] = 0;
    --alive_faces_;
    cb0 = x;
    cb1 = y == kNone ? kNone : next_he(y);
    if (cv0 == kNone) cv0 = y;
    if (cv1 == kNone) cv1 = x == kNone ? kNone : next_he(x);
  }
  vertex_alive_[u] = 0;
  fix_vout(v, cv0, cv1, vout_[u]);
  if (a != kNone) fix_vout(a, ca0, ca1, kNone);
  if (b != kNone) fix_vout(b, cb0, cb1, kNone);
  if (!q_.empty()) q_[v].add(q_[u]);
}

void Simplifier::try_place(std::uint32_t v) {
  // Optional placement: move v to its quadric's minimiser when that turns no face too far.
  if (boundary_vertex(v)) return;
  if (!params_.locked.empty() && params_.locked[v] != 0) return;
  Vec3d target_p;
  if (!q_[v].minimiser_near(pos(v), target_p)) return;
  // Keep the move local: no further than the longest edge at v.
  double reach2 = 0.0;
  for_each_neighbour(
      v, [&](std::uint32_t w) { reach2 = std::max(reach2, (pos(w) - pos(v)).squaredNorm()); });
  if ((target_p - pos(v)).squaredNorm() > reach2) return;
  bool ok = true;
  for_each_out(v, [&](std::uint32_t h) {
    if (!ok) return;
    const Vec3d pp = pos(target(h));
    const Vec3d pq = pos(origin(prev_he(h)));
    const Vec3d c_old = (pp - pos(v)).cross(pq - pos(v));
    const Vec3d c_new = (pp - target_p).cross(pq - target_p);
    const double lo = c_old.norm(), ln = c_new.norm();
    if (!(ln > 1e-10 * ((pp - target_p).squaredNorm() + (pq - target_p).squaredNorm())) ||
        c_old.dot(c_new) < cos_max_ * lo * ln) {
      ok = false;
    }
  });
  // Rounded to the output's float, so that the costs see the position the output will have.
  if (ok) p_[v] = target_p.cast<float>().cast<double>();
}

std::uint32_t Simplifier::collapse_edge(std::uint32_t e, double cost, SimplifyReport& r) {
  const bool flip = edge_flip_[e] == 1;
  const bool to_point = edge_flip_[e] == 2;
  const std::uint32_t u = flip ? target(e) : origin(e);
  const std::uint32_t v = flip ? origin(e) : target(e);
  const std::uint32_t huv = flip ? twin_[e] : e;
  const std::uint32_t hvu = flip ? e : twin_[e];
  if (!link_ok(u, v, huv, hvu)) return kNone;  // back when a neighbour's collapse re-costs it
  Vec3d point;
  if (to_point && !edge_point(u, v, point)) return kNone;  // cannot happen: costed with it
  // What the collapse changes: the faces u had (now v's), so the fans of u's neighbours (v, the
  // two opposite vertices and the rest of u's ring). A neighbour of v that was not u's keeps
  // its fan, face for face and point for point (v does not move), so its cached costs stay
  // exact and it is not marked: fewer stale edges to re-cost. When placement moves v, every
  // neighbour of v is marked after the move.
  ++clock_;
  for_each_neighbour(u, [&](std::uint32_t w) { mark_changed(w); });
  collapse(u, v, huv, hvu);  // refreshes the faces it gives to v
  ++r.collapses;
  r.max_cost = std::max(r.max_cost, cost);
  if (params_.placement == Placement::kQuadric || to_point) {
    if (to_point) {
      p_[v] = point;
    } else {
      try_place(v);
    }
    for_each_neighbour(v, [&](std::uint32_t w) { mark_changed(w); });
    for_each_out(v, [&](std::uint32_t h) { refresh_face(h / 3); });
  }
  mark_changed(v);
  return v;
}

void Simplifier::run_greedy(std::size_t target_count, SimplifyReport& r) {
  for (std::size_t i = heap_.size() / 2; i-- > 0;) sift_down(i);
  // The collapse loop: allocates nothing (every array was sized in build()).
  while (alive_faces_ > target_count && !heap_.empty()) {
    const HeapItem top = heap_.front();
    const std::uint32_t e = top.edge;
    if (!current(e)) {
      // Lazy update: an edge whose neighbourhood changed is re-costed when it reaches the top.
      heap_set(e, cost_edge(e));
      continue;
    }
    heap_remove(e);
    const std::uint32_t v = collapse_edge(e, static_cast<double>(top.cost), r);
    if (v == kNone) continue;
    // v's edges still in the heap are re-costed lazily (they are stale now); the merged ones, and
    // any that were illegal before, are costed now.
    for_each_edge(v, [&](std::uint32_t h) {
      const std::uint32_t c = canonical(h);
      if (heap_pos_[c] == kNone) heap_set(c, cost_edge(c));
    });
  }
}

void Simplifier::run_batched(std::size_t target_count, SimplifyReport& r) {
  // The candidates in cost order (heap_ holds them as a sorted list, not as a heap).
  std::sort(heap_.begin(), heap_.end(), before);
  while (alive_faces_ > target_count && !heap_.empty()) {
    // One pass: every candidate in cost order up to the limit, collapsed when its cost is current.
    // A candidate whose endpoint a collapse of this pass changed is stale: it waits for the
    // re-costing after the pass, so no collapse is made on a stale cost, and the collapses of a
    // pass are spread over the mesh instead of piling up where the last one made edges cheap.
    // (Never below the goal-th cost itself: a cost can round a hair below zero, and scaled up it
    // would then shut out even the first candidate.)
    const std::size_t goal = alive_faces_ - target_count;
    const float limit = goal < heap_.size()
                            ? std::max(heap_[goal].cost, heap_[goal].cost * kPassSlack)
                            : std::numeric_limits<float>::infinity();
    touched_.clear();
    ++pass_;
    ++r.passes;
    std::size_t i = 0;
    for (; i < heap_.size() && alive_faces_ > target_count; ++i) {
      const HeapItem item = heap_[i];
      if (item.cost > limit) break;
      // current() is false for an edge a collapse of this pass removed or merged (its endpoints
      // changed), so a dead entry is never collapsed.
      if (current(item.edge)) collapse_edge(item.edge, static_cast<double>(item.cost), r);
    }
    if (alive_faces_ <= target_count) break;  // the target: no re-costing left to do
    // The rest of the list, less the entries this pass made stale or removed.
    std::size_t kept = 0;
    for (std::size_t k = i; k < heap_.size(); ++k) {
      const std::uint32_t e = heap_[k].edge;
      if (face_alive_[e / 3] && canonical(e) == e && current(e)) heap_[kept++] = heap_[k];
    }
    heap_.resize(kept);
    // Every edge at a vertex the pass changed, re-costed (edges that were illegal or merged
    // included), sorted, and merged in from the back. Each is costed once: cost_edge makes it
    // current. The buffers hold one entry per halfedge (sized in build()).
    recost_.clear();
    for (std::uint32_t w : touched_) {
      if (!vertex_alive_[w]) continue;
      for_each_edge(w, [&](std::uint32_t h) {
        const std::uint32_t c = canonical(h);
        if (current(c)) return;
        const double cost = cost_edge(c);
        if (std::isfinite(cost)) recost_.push_back(HeapItem{static_cast<float>(cost), c});
      });
    }
    std::sort(recost_.begin(), recost_.end(), before);
    std::size_t a = kept, b = recost_.size(), out = kept + recost_.size();
    heap_.resize(out);
    while (b > 0) {
      if (a > 0 && before(recost_[b - 1], heap_[a - 1])) {
        heap_[--out] = heap_[--a];
      } else {
        heap_[--out] = recost_[--b];
      }
    }
  }
}

void Simplifier::mark_changed(std::uint32_t w) {
  changed_[w] = clock_;
  if (params_.order == Order::kBatched && touched_pass_[w] != pass_) {
    touched_pass_[w] = pass_;
    touched_.push_back(w);
  }
}

void Simplifier::write_back(SimplifyReport& r) {
  const std::size_t nv = mesh_.positions.size();
  const std::size_t nf = mesh_.faces.size();
  std::vector<std::uint32_t> remap(nv, kNone);
  std::vector<Vec3f> positions;
  positions.reserve(nv);
  for (std::uint32_t v = 0; v < nv; ++v) {
    if (!vertex_alive_[v]) continue;
    remap[v] = static_cast<std::uint32_t>(positions.size());
    positions.push_back(p_[v].cast<float>());
    if (use_mask_ && params_.preserve[v] >= 0.0f) ++r.preserved_vertices_kept;
  }
  std::vector<Face> faces;
  faces.reserve(alive_faces_);
  for (std::uint32_t f = 0; f < nf; ++f) {
    if (!face_alive_[f]) continue;
    faces.push_back({remap[f_[3 * f]], remap[f_[3 * f + 1]], remap[f_[3 * f + 2]]});
  }
  mesh_.positions = std::move(positions);
  mesh_.faces = std::move(faces);
  r.output_faces = mesh_.faces.size();
  r.output_vertices = mesh_.positions.size();
}

SimplifyReport Simplifier::run() {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  SimplifyReport r;
  const std::size_t nv = mesh_.positions.size();
  const std::size_t nf = mesh_.faces.size();
  r.input_faces = nf;
  r.input_vertices = nv;

  simplify_parts::validate(params_, nv, nf);
  const std::size_t target_count = simplify_parts::target_face_count(params_, nf);
  r.target_faces = target_count;
  r.working_set_bytes = working_set_bytes(nv, nf);
  if (params_.memory_budget_bytes != 0 && r.working_set_bytes > params_.memory_budget_bytes) {
    throw MemoryBudgetError("simplify: a mesh of " + std::to_string(nv) + " vertices and " +
                            std::to_string(nf) + " faces needs " +
                            std::to_string((r.working_set_bytes + (1u << 20) - 1) >> 20) +
                            " MiB of working memory, over the budget of " +
                            std::to_string(params_.memory_budget_bytes >> 20) + " MiB");
  }
  cos_max_ = std::cos(params_.max_normal_change_deg * std::numbers::pi / 180.0);
  use_mask_ = !params_.preserve.empty();
  lab_.clear();
  if (!params_.colours.empty() && params_.colour_weight > 0.0) {
    lab_.reserve(nv);
    for (const Rgb8 c : params_.colours) {
      const Lab l = to_lab(c);
      lab_.emplace_back(static_cast<float>(l.l), static_cast<float>(l.a), static_cast<float>(l.b));
    }
  }

  build();
  for (std::size_t v = 0; v < nv; ++v) {
    if (use_mask_ && params_.preserve[v] >= 0.0f && vertex_alive_[v]) ++r.preserved_vertices_in;
  }
  const auto t1 = Clock::now();

  // Initial costs: every edge once, by its canonical halfedge. Non-preserved edges first, so that
  // Ebar (Algorithm 1, step 3) is known for the others.
  double sum = 0.0;
  std::size_t count = 0;
  for (int pass = 0; pass < (use_mask_ ? 2 : 1); ++pass) {
    if (pass == 1) mean_cost_ = count > 0 ? sum / static_cast<double>(count) : 1.0;
    for (std::uint32_t h = 0; h < f_.size(); ++h) {
      if (canonical(h) != h) continue;
      const std::uint32_t x = origin(h), y = target(h);
      const bool masked = use_mask_ && (params_.preserve[x] >= 0.0f || params_.preserve[y] >= 0.0f);
      if (use_mask_ && masked != (pass == 1)) continue;
      double geometric = 0.0;
      const double cost = cost_edge(h, &geometric);
      if (!std::isfinite(cost)) continue;
      if (!masked) {
        sum += geometric;
        ++count;
      }
      heap_pos_[h] = static_cast<std::uint32_t>(heap_.size());
      heap_.push_back(HeapItem{static_cast<float>(cost), h});
    }
  }
  if (!use_mask_) mean_cost_ = count > 0 ? sum / static_cast<double>(count) : 0.0;
  r.mean_cost_start = mean_cost_;

  if (params_.order == Order::kBatched) {
    run_batched(target_count, r);
  } else {
    run_greedy(target_count, r);
  }
  r.stopped_early = alive_faces_ > target_count;
  const auto t2 = Clock::now();

  write_back(r);
  r.setup_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  r.simplify_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
  return r;
}

}  // namespace

SimplifyReport simplify(TriMesh& mesh, const SimplifyParams& params) {
  Simplifier s(mesh, params);
  return s.run();
}

}  // namespace booth::core
