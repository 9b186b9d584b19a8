// SPDX-License-Identifier: Apache-2.0
// A LOD level's texture atlas and its baked colour (texture_bake.hpp).

#include "booth/core/texture_bake.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <queue>
#include <stdexcept>
#include <string>
#include <tuple>
#include <unordered_map>
#include <utility>

namespace booth::core {
namespace {

using Vec2d = Eigen::Vector2d;
using Triangle2 = std::array<Vec2d, 3>;
constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

// A chart's largest radius, as a share of the mesh's bounding-box diagonal: a chart grown across
// the whole front of a body (torso, arms and legs) fills a third of its bounding box; charts of
// at most this radius fill twice as much of the texture (docs/decisions.md, "The LOD levels'
// textures").
constexpr double kChartRadius = 0.09;
// How much further from a chart's axis a small chart's face may be to join it.
constexpr double kJoinExtraDeg = 20.0;

void check_params(const AtlasParams& p) {
  if (p.size < 16 || p.size > 8192) {
    throw std::invalid_argument("atlas size " + std::to_string(p.size) + ": must be 16 to 8192");
  }
  if (p.gutter < 1 || p.gutter > p.size / 8) {
    throw std::invalid_argument("atlas gutter " + std::to_string(p.gutter) +
                                ": must be 1 to size / 8 (" + std::to_string(p.size / 8) + ")");
  }
  if (!(p.max_chart_angle_deg > 0.0 && p.max_chart_angle_deg <= 80.0)) {
    throw std::invalid_argument("atlas max_chart_angle_deg " +
                                std::to_string(p.max_chart_angle_deg) + ": must be in (0, 80]");
  }
}

void check_mesh(const TriMesh& mesh) {
  if (mesh.faces.empty()) throw std::invalid_argument("atlas: the mesh has no faces");
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    if (!mesh.positions[v].allFinite()) {
      throw std::invalid_argument("atlas: vertex " + std::to_string(v) + " is not finite");
    }
  }
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (const std::uint32_t v : mesh.faces[f]) {
      if (v >= mesh.positions.size()) {
        throw std::invalid_argument("atlas: face " + std::to_string(f) + " names vertex " +
                                    std::to_string(v) + " of " +
                                    std::to_string(mesh.positions.size()));
      }
    }
  }
}

// The face across each edge (corner k to k + 1) where exactly two faces share it, else kNone.
std::vector<std::array<std::uint32_t, 3>> face_neighbours(const TriMesh& mesh) {
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> by_edge;
  by_edge.reserve(3 * mesh.faces.size());
  const auto key = [](std::uint32_t a, std::uint32_t b) {
    return (std::uint64_t{std::min(a, b)} << 32) | std::max(a, b);
  };
  for (std::uint32_t f = 0; f < mesh.faces.size(); ++f) {
    for (int k = 0; k < 3; ++k)
      by_edge[key(mesh.faces[f][k], mesh.faces[f][(k + 1) % 3])].push_back(f);
  }
  std::vector<std::array<std::uint32_t, 3>> out(mesh.faces.size(), {kNone, kNone, kNone});
  for (std::uint32_t f = 0; f < mesh.faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const auto& faces = by_edge[key(mesh.faces[f][k], mesh.faces[f][(k + 1) % 3])];
      if (faces.size() == 2) out[f][k] = faces[0] == f ? faces[1] : faces[0];
    }
  }
  return out;
}

// Whether two triangles' interiors overlap by more than eps (metres): the separating axis test
// over the six edge normals. Triangles sharing an edge or a corner touch, and do not overlap.
bool overlaps(const Triangle2& a, const Triangle2& b, double eps) {
  for (const Triangle2* t : {&a, &b}) {
    for (int k = 0; k < 3; ++k) {
      const Vec2d e = (*t)[(k + 1) % 3] - (*t)[k];
      const double length = e.norm();
      if (length == 0.0) continue;
      const Vec2d n(-e.y() / length, e.x() / length);
      double a_lo = std::numeric_limits<double>::max(), a_hi = -a_lo;
      double b_lo = a_lo, b_hi = a_hi;
      for (int i = 0; i < 3; ++i) {
        a_lo = std::min(a_lo, n.dot(a[i]));
        a_hi = std::max(a_hi, n.dot(a[i]));
        b_lo = std::min(b_lo, n.dot(b[i]));
        b_hi = std::max(b_hi, n.dot(b[i]));
      }
      if (a_hi - b_lo <= eps || b_hi - a_lo <= eps) return false;
    }
  }
  return true;
}

// The projected triangles of the chart being grown, hashed into square cells, for the overlap
// test of each face offered to it.
class ChartGrid {
 public:
  explicit ChartGrid(double cell) : cell_(cell) {}

  [[nodiscard]] bool overlaps_any(const Triangle2& t, double eps) const {
    bool hit = false;
    for (const std::uint32_t i : large_) hit = hit || overlaps(t, triangles_[i], eps);
    if (spans_too_many_cells(t)) {  // a long sliver: against every triangle, not cell by cell
      for (const Triangle2& other : triangles_) hit = hit || overlaps(t, other, eps);
      return hit;
    }
    for_cells(t, [&](std::uint64_t key) {
      const auto it = cells_.find(key);
      if (it == cells_.end()) return;
      for (const std::uint32_t i : it->second) hit = hit || overlaps(t, triangles_[i], eps);
    });
    return hit;
  }

  void add(const Triangle2& t) {
    const auto index = static_cast<std::uint32_t>(triangles_.size());
    triangles_.push_back(t);
    if (spans_too_many_cells(t)) {
      large_.push_back(index);
      return;
    }
    for_cells(t, [&](std::uint64_t key) { cells_[key].push_back(index); });
  }

 private:
  // A triangle across more than kMaxCellsAcross cells either way is kept out of the cells (a
  // sliver a metre long in a grid of millimetres would fill a million of them).
  static constexpr double kMaxCellsAcross = 16.0;
  [[nodiscard]] bool spans_too_many_cells(const Triangle2& t) const {
    const Vec2d extent = (t[0].cwiseMax(t[1]).cwiseMax(t[2]) - t[0].cwiseMin(t[1]).cwiseMin(t[2]));
    return extent.maxCoeff() / cell_ > kMaxCellsAcross;
  }

  template <class F>
  void for_cells(const Triangle2& t, F&& visit) const {
    const Vec2d lo = t[0].cwiseMin(t[1]).cwiseMin(t[2]) / cell_;
    const Vec2d hi = t[0].cwiseMax(t[1]).cwiseMax(t[2]) / cell_;
    for (auto y = static_cast<std::int64_t>(std::floor(lo.y()));
         y <= static_cast<std::int64_t>(std::floor(hi.y())); ++y) {
      for (auto x = static_cast<std::int64_t>(std::floor(lo.x()));
           x <= static_cast<std::int64_t>(std::floor(hi.x())); ++x) {
        visit((static_cast<std::uint64_t>(x) << 32) ^ static_cast<std::uint64_t>(y & 0xffffffff));
      }
    }
  }

  double cell_;
  std::vector<Triangle2> triangles_;
  std::vector<std::uint32_t> large_;  // the triangles not in the cells
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells_;
};

// One chart: its faces, projected orthographically onto the plane through `origin` across `axis`.
struct Chart {
  Vec3d axis = Vec3d::UnitZ();
  Vec3d t1 = Vec3d::UnitX();
  Vec3d t2 = Vec3d::UnitY();
  Vec3d origin = Vec3d::Zero();
  std::vector<std::uint32_t> faces;
  std::vector<Triangle2> corners;  // each face's corners on the chart's plane, metres
  ChartGrid grid{1.0};
  Vec2d lo = Vec2d::Zero();
  Vec2d hi = Vec2d::Zero();

  [[nodiscard]] Triangle2 project(const TriMesh& mesh, std::uint32_t f) const {
    Triangle2 t;
    for (int k = 0; k < 3; ++k) {
      const Vec3d d = mesh.positions[mesh.faces[f][k]].cast<double>() - origin;
      t[k] = Vec2d(d.dot(t1), d.dot(t2));
    }
    return t;
  }
  void add(std::uint32_t f, const Triangle2& t) {
    faces.push_back(f);
    corners.push_back(t);
    grid.add(t);
  }
};

// The tangent plane of a unit normal: two unit axes across it.
std::pair<Vec3d, Vec3d> plane_axes(const Vec3d& n) {
  const Vec3d helper = std::abs(n.x()) < 0.9 ? Vec3d::UnitX() : Vec3d::UnitY();
  const Vec3d t1 = n.cross(helper).normalized();
  return {t1, n.cross(t1)};
}

// What growing and joining charts share.
struct ChartContext {
  const TriMesh& mesh;
  const std::vector<Vec3d>& normals;
  const std::vector<std::array<std::uint32_t, 3>>& neighbours;
  double cell = 1.0;        // the grids' cell, metres
  double eps = 0.0;         // the overlap tolerance, metres
  double max_radius = 0.0;  // of a chart, from its seed's first corner, metres
};

// Grows one chart from `seed` (see texture_bake.hpp), marking its faces in chart_of.
Chart grow_chart(const ChartContext& ctx, std::uint32_t seed, std::uint32_t id, double min_cos,
                 std::vector<std::uint32_t>& chart_of, std::vector<std::uint32_t>& tried_by) {
  Chart chart;
  chart.grid = ChartGrid(ctx.cell);
  const bool flat = ctx.normals[seed].squaredNorm() == 0.0;  // a face of zero area
  chart.axis = flat ? Vec3d::UnitZ() : ctx.normals[seed];
  std::tie(chart.t1, chart.t2) = plane_axes(chart.axis);
  chart.origin = ctx.mesh.positions[ctx.mesh.faces[seed][0]].cast<double>();
  // Compact charts, but never smaller than a few of the seed's own faces (a flat side is one).
  const Triangle2 seed_corners = chart.project(ctx.mesh, seed);
  const double max_radius =
      std::max(ctx.max_radius, 3.0 * std::max({seed_corners[1].norm(), seed_corners[2].norm()}));
  std::priority_queue<std::pair<double, std::uint32_t>> offered;
  const auto take = [&](std::uint32_t f, const Triangle2& t) {
    chart_of[f] = id;
    chart.add(f, t);
    for (const std::uint32_t g : ctx.neighbours[f]) {
      if (g != kNone && chart_of[g] == kNone && tried_by[g] != id) {
        offered.emplace(ctx.normals[g].dot(chart.axis), g);
      }
    }
  };
  take(seed, chart.project(ctx.mesh, seed));
  if (flat) return chart;  // a chart of its own
  while (!offered.empty()) {
    const auto [cosine, f] = offered.top();
    offered.pop();
    if (chart_of[f] != kNone || tried_by[f] == id) continue;
    tried_by[f] = id;  // the chart only grows: a face refused once stays refused
    if (cosine < min_cos) continue;
    const Triangle2 t = chart.project(ctx.mesh, f);
    const bool near = std::max({t[0].norm(), t[1].norm(), t[2].norm()}) <= max_radius;
    if (near && !chart.grid.overlaps_any(t, ctx.eps)) take(f, t);
  }
  return chart;
}

// The faces of charts smaller than kSmallChart faces join a neighbouring larger chart whose
// axis lies within `join_cos` of their normal, where their projection overlaps none of its faces
// (each texel-wide gutter and box of a one-face chart costs more texture than the face covers).
// The emptied charts are dropped and chart_of renumbered.
constexpr std::size_t kSmallChart = 6;
void join_small_charts(const ChartContext& ctx, double join_cos, std::vector<Chart>& charts,
                       std::vector<std::uint32_t>& chart_of) {
  std::vector<std::size_t> initial(charts.size());
  for (std::size_t c = 0; c < charts.size(); ++c) initial[c] = charts[c].faces.size();
  std::vector<std::uint8_t> moved(ctx.mesh.faces.size(), 0);
  for (int pass = 0; pass < 3; ++pass) {
    for (std::size_t c = 0; c < charts.size(); ++c) {
      if (initial[c] >= kSmallChart) continue;
      for (const std::uint32_t f : charts[c].faces) {
        if (moved[f] != 0 || ctx.normals[f].squaredNorm() == 0.0) continue;
        std::uint32_t best = kNone;
        double best_cos = join_cos;
        for (const std::uint32_t g : ctx.neighbours[f]) {
          if (g == kNone) continue;
          const std::uint32_t d = chart_of[g];
          if (d == c || initial[d] < kSmallChart) continue;
          const double cosine = ctx.normals[f].dot(charts[d].axis);
          if (cosine >= best_cos) {
            const Triangle2 t = charts[d].project(ctx.mesh, f);
            if (!charts[d].grid.overlaps_any(t, ctx.eps)) {
              best = d;
              best_cos = cosine;
            }
          }
        }
        if (best == kNone) continue;
        charts[best].add(f, charts[best].project(ctx.mesh, f));
        chart_of[f] = best;
        moved[f] = 1;
      }
    }
  }
  const std::vector<std::uint32_t> owner = chart_of;
  std::vector<Chart> kept;
  for (std::size_t c = 0; c < charts.size(); ++c) {
    Chart left = std::move(charts[c]);
    std::vector<std::uint32_t> faces;
    std::vector<Triangle2> corners;
    for (std::size_t i = 0; i < left.faces.size(); ++i) {
      if (owner[left.faces[i]] != c) continue;  // joined another chart
      faces.push_back(left.faces[i]);
      corners.push_back(left.corners[i]);
    }
    if (faces.empty()) continue;
    left.faces = std::move(faces);
    left.corners = std::move(corners);
    for (const std::uint32_t f : left.faces) chart_of[f] = static_cast<std::uint32_t>(kept.size());
    kept.push_back(std::move(left));
  }
  charts = std::move(kept);
}

// Turns the chart to the smallest of its bounding boxes over 5-degree steps, and records it.
void orient_chart(Chart& chart) {
  double best_area = std::numeric_limits<double>::max();
  double best_angle = 0.0;
  for (int step = 0; step < 18; ++step) {
    const double angle = step * 5.0 * std::numbers::pi / 180.0;
    const double c = std::cos(angle), s = std::sin(angle);
    Vec2d lo = Vec2d::Constant(std::numeric_limits<double>::max()), hi = -lo;
    for (const Triangle2& t : chart.corners) {
      for (const Vec2d& p : t) {
        const Vec2d r(c * p.x() - s * p.y(), s * p.x() + c * p.y());
        lo = lo.cwiseMin(r);
        hi = hi.cwiseMax(r);
      }
    }
    const double area = (hi - lo).prod();
    if (area < best_area) {
      best_area = area;
      best_angle = angle;
    }
  }
  const double c = std::cos(best_angle), s = std::sin(best_angle);
  chart.lo = Vec2d::Constant(std::numeric_limits<double>::max());
  chart.hi = -chart.lo;
  for (Triangle2& t : chart.corners) {
    for (Vec2d& p : t) {
      p = Vec2d(c * p.x() - s * p.y(), s * p.x() + c * p.y());
      chart.lo = chart.lo.cwiseMin(p);
      chart.hi = chart.hi.cwiseMax(p);
    }
  }
}

// Scales the chart by its faces' area-weighted mean weight: its share of the texture's density.
void weigh_chart(Chart& chart, const std::vector<double>& areas, std::span<const float> weight) {
  double sum = 0.0, area = 0.0;
  for (const std::uint32_t f : chart.faces) {
    sum += areas[f] * weight[f];
    area += areas[f];
  }
  const double k = area > 0.0 ? sum / area : weight[chart.faces.front()];
  for (Triangle2& t : chart.corners) {
    for (Vec2d& p : t) p *= k;
  }
  chart.lo *= k;
  chart.hi *= k;
}

// Where each chart's box goes at `texels_per_m` (its lowest corner, in texels), in shelves of
// charts taken tallest first; empty when they do not fit.
std::vector<Vec2d> pack_shelves(const std::vector<Chart>& charts,
                                const std::vector<std::size_t>& tallest_first, double texels_per_m,
                                int size, int gutter) {
  std::vector<Vec2d> at(charts.size());
  const double limit = size - gutter;
  double x = gutter, y = gutter, shelf = 0.0;
  for (const std::size_t c : tallest_first) {
    // At least a texel, and one more for the texel centres the chart's edges may fall between:
    // so the smallest box is the same at any density, and "fits at none" means "fits at some".
    const Vec2d box = ((charts[c].hi - charts[c].lo) * texels_per_m).array().ceil().max(1.0) + 1.0;
    if (x + box.x() > limit) {
      x = gutter;
      y += shelf + gutter;
      shelf = 0.0;
    }
    if (x + box.x() > limit || y + box.y() > limit) return {};
    at[c] = Vec2d(x, y);
    x += box.x() + gutter;
    shelf = std::max(shelf, box.y());
  }
  return at;
}

double triangle_area(const Triangle2& t) {
  return 0.5 *
         std::abs((t[1] - t[0]).x() * (t[2] - t[0]).y() - (t[1] - t[0]).y() * (t[2] - t[0]).x());
}

}  // namespace

UvAtlas make_uv_atlas(const TriMesh& mesh, const AtlasParams& params) {
  check_params(params);
  check_mesh(mesh);
  if (!params.face_weight.empty() && params.face_weight.size() != mesh.faces.size()) {
    throw std::invalid_argument("atlas: " + std::to_string(params.face_weight.size()) +
                                " face weights for " + std::to_string(mesh.faces.size()) +
                                " faces");
  }
  for (const float w : params.face_weight) {
    if (!(w >= 0.01f && w <= 100.0f)) {
      throw std::invalid_argument("atlas: a face weight of " + std::to_string(w) +
                                  ": must be in [0.01, 100]");
    }
  }
  const std::size_t n = mesh.faces.size();
  std::vector<Vec3d> normals(n);
  std::vector<double> areas(n);
  double edge_sum = 0.0;
  for (std::size_t f = 0; f < n; ++f) {
    const Vec3d cross = face_cross(mesh, f);
    areas[f] = 0.5 * cross.norm();
    normals[f] = areas[f] > 0.0 ? Vec3d(cross.normalized()) : Vec3d::Zero();
    for (int k = 0; k < 3; ++k) {
      edge_sum +=
          (mesh.positions[mesh.faces[f][(k + 1) % 3]] - mesh.positions[mesh.faces[f][k]]).norm() /
          3.0;
    }
  }
  const double mean_edge = std::max(edge_sum / static_cast<double>(n), 1e-9);
  const double min_cos = std::cos(params.max_chart_angle_deg * std::numbers::pi / 180.0);
  const std::vector<std::array<std::uint32_t, 3>> neighbours = face_neighbours(mesh);

  std::vector<std::uint32_t> seeds(n);
  for (std::uint32_t f = 0; f < n; ++f) seeds[f] = f;
  std::stable_sort(seeds.begin(), seeds.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return areas[a] > areas[b]; });
  std::vector<std::uint32_t> chart_of(n, kNone), tried_by(n, kNone);
  Vec3f box_lo = mesh.positions[mesh.faces[0][0]], box_hi = box_lo;
  for (const Face& face : mesh.faces) {
    for (const std::uint32_t v : face) {
      box_lo = box_lo.cwiseMin(mesh.positions[v]);
      box_hi = box_hi.cwiseMax(mesh.positions[v]);
    }
  }
  const double diagonal = (box_hi - box_lo).cast<double>().norm();
  const ChartContext ctx{
      mesh, normals, neighbours, 2.0 * mean_edge, 1e-9 * mean_edge, kChartRadius * diagonal};
  std::vector<Chart> charts;
  for (const std::uint32_t seed : seeds) {
    if (chart_of[seed] != kNone) continue;
    charts.push_back(grow_chart(ctx, seed, static_cast<std::uint32_t>(charts.size()), min_cos,
                                chart_of, tried_by));
  }
  const double join_deg = std::min(params.max_chart_angle_deg + kJoinExtraDeg, 80.0);
  join_small_charts(ctx, std::cos(join_deg * std::numbers::pi / 180.0), charts, chart_of);
  for (Chart& chart : charts) {
    orient_chart(chart);
    if (!params.face_weight.empty()) weigh_chart(chart, areas, params.face_weight);
  }

  // The largest density that packs: bisection between none and the density of a perfect fill.
  std::vector<std::size_t> tallest_first(charts.size());
  double box_area = 0.0, longest = 0.0;
  for (std::size_t c = 0; c < charts.size(); ++c) {
    tallest_first[c] = c;
    const Vec2d extent = charts[c].hi - charts[c].lo;
    box_area += extent.prod();
    longest = std::max(longest, extent.maxCoeff());
  }
  std::stable_sort(tallest_first.begin(), tallest_first.end(), [&](std::size_t a, std::size_t b) {
    return charts[a].hi.y() - charts[a].lo.y() > charts[b].hi.y() - charts[b].lo.y();
  });
  const double usable = params.size - 2.0 * params.gutter;
  double hi = longest > 0.0 ? usable / longest : usable;
  if (box_area > 0.0) hi = std::min(hi, usable / std::sqrt(box_area));
  double lo = 0.0;
  std::vector<Vec2d> placed = pack_shelves(charts, tallest_first, lo, params.size, params.gutter);
  if (placed.empty() && params.grow_to_fit && params.size < 8192) {
    AtlasParams larger = params;
    larger.size = std::min(2 * params.size, 8192);
    return make_uv_atlas(mesh, larger);
  }
  if (placed.empty()) {
    throw std::invalid_argument("atlas: the mesh's " + std::to_string(charts.size()) +
                                " charts do not fit a " + std::to_string(params.size) +
                                "-texel texture");
  }
  for (int i = 0; i < 40; ++i) {
    const double mid = 0.5 * (lo + hi);
    std::vector<Vec2d> trial = pack_shelves(charts, tallest_first, mid, params.size, params.gutter);
    if (trial.empty()) {
      hi = mid;
    } else {
      lo = mid;
      placed = std::move(trial);
    }
  }

  UvAtlas atlas;
  atlas.size = params.size;
  atlas.gutter = params.gutter;
  atlas.corner_uv.resize(n);
  atlas.chart = std::move(chart_of);
  atlas.charts = charts.size();
  atlas.texels_per_m = lo;
  double covered = 0.0;
  const double size = params.size;
  for (std::size_t c = 0; c < charts.size(); ++c) {
    for (std::size_t i = 0; i < charts[c].faces.size(); ++i) {
      Triangle2 texels;
      for (int k = 0; k < 3; ++k) {
        texels[k] = placed[c] + (charts[c].corners[i][k] - charts[c].lo) * lo + Vec2d(0.5, 0.5);
        atlas.corner_uv[charts[c].faces[i]][k] = (texels[k] / size).cast<float>();
      }
      covered += triangle_area(texels);
    }
  }
  atlas.fill = covered / (size * size);

  return atlas;
}

namespace {

// The colour of `source` at the point closest to p.
Rgb8 source_colour(const Vec3d& p, const TriMesh& source, const TriangleBvh& bvh,
                   std::span<const Rgb8> colours) {
  const TriangleBvh::Hit hit = bvh.closest(p);
  const Face& f = source.faces[hit.face];
  const Vec3d bary =
      barycentric(hit.point, source.positions[f[0]].cast<double>(),
                  source.positions[f[1]].cast<double>(), source.positions[f[2]].cast<double>());
  return interpolate(colours[f[0]], colours[f[1]], colours[f[2]], bary);
}

// The closest point of triangle t to c (2D), as barycentric weights.
Vec3d closest_in_triangle(const Vec2d (&t)[3], const Vec2d& c, double det) {
  const double w1 = ((c - t[0]).x() * (t[2] - t[0]).y() - (c - t[0]).y() * (t[2] - t[0]).x()) / det;
  const double w2 = ((t[1] - t[0]).x() * (c - t[0]).y() - (t[1] - t[0]).y() * (c - t[0]).x()) / det;
  if (1.0 - w1 - w2 >= 0.0 && w1 >= 0.0 && w2 >= 0.0) return Vec3d(1.0 - w1 - w2, w1, w2);
  double best = std::numeric_limits<double>::max();
  Vec3d out(1.0, 0.0, 0.0);
  for (int k = 0; k < 3; ++k) {
    const Vec2d a = t[k], e = t[(k + 1) % 3] - t[k];
    const double along = std::clamp((c - a).dot(e) / std::max(e.squaredNorm(), 1e-300), 0.0, 1.0);
    const double d = (a + along * e - c).squaredNorm();
    if (d < best) {
      best = d;
      out = Vec3d::Zero();
      out[k] = 1.0 - along;
      out[(k + 1) % 3] = along;
    }
  }
  return out;
}

// colour_detail_weights: the colour difference (dE76) across a face that earns it the base texel
// density, and the range of the weights (a chart of one colour needs few texels, one of the
// face's features many).
constexpr double kDetailUnit = 4.0;
constexpr double kMinDetailWeight = 0.25;
constexpr double kMaxDetailWeight = 2.0;

// How far (texels) beyond a face the texels it touches lie: half a texel's diagonal, so that a
// face too small to hold a texel centre still colours the texels it lies on.
constexpr double kTouchReach = 0.7072;

// The texels of each face: first those whose centres lie inside a face (`inside`), then, where
// none did, those whose centres lie within kTouchReach of one, at the face's closest point; each
// the source's colour at the point of source closest to the face's point there.
void bake_faces(const TriMesh& mesh, const UvAtlas& atlas, const TriMesh& source,
                const TriangleBvh& bvh, std::span<const Rgb8> colours, bool inside, Texture& out,
                std::vector<std::uint8_t>& filled) {
  const int size = atlas.size;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    Vec2d t[3];
    Vec3d p[3];
    for (int k = 0; k < 3; ++k) {
      t[k] = atlas.corner_uv[f][k].cast<double>() * size;
      p[k] = mesh.positions[mesh.faces[f][k]].cast<double>();
    }
    const double det =
        (t[1] - t[0]).x() * (t[2] - t[0]).y() - (t[1] - t[0]).y() * (t[2] - t[0]).x();
    if (det == 0.0) continue;
    const double reach = inside ? 0.0 : kTouchReach;
    const Vec2d lo = t[0].cwiseMin(t[1]).cwiseMin(t[2]).array() - reach;
    const Vec2d hi = t[0].cwiseMax(t[1]).cwiseMax(t[2]).array() + reach;
    const int x0 = std::max(0, static_cast<int>(std::floor(lo.x() - 0.5)));
    const int y0 = std::max(0, static_cast<int>(std::floor(lo.y() - 0.5)));
    const int x1 = std::min(size - 1, static_cast<int>(std::ceil(hi.x() - 0.5)));
    const int y1 = std::min(size - 1, static_cast<int>(std::ceil(hi.y() - 0.5)));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const std::size_t at = static_cast<std::size_t>(y) * static_cast<std::size_t>(size) +
                               static_cast<std::size_t>(x);
        if (filled[at] != 0) continue;
        const Vec2d c(x + 0.5, y + 0.5);
        const Vec3d w = closest_in_triangle(t, c, det);
        const Vec2d q = w[0] * t[0] + w[1] * t[1] + w[2] * t[2];
        if (inside ? (q - c).squaredNorm() > 1e-18 : (q - c).norm() > kTouchReach) continue;
        const Rgb8 colour =
            source_colour(w[0] * p[0] + w[1] * p[1] + w[2] * p[2], source, bvh, colours);
        out.rgb[3 * at] = colour.r;
        out.rgb[3 * at + 1] = colour.g;
        out.rgb[3 * at + 2] = colour.b;
        filled[at] = 1;
      }
    }
  }
}

// One ring of edge padding: each empty texel beside a filled one takes their mean.
void dilate_once(Texture& tex, std::vector<std::uint8_t>& filled) {
  const int size = tex.width;
  const std::vector<std::uint8_t> before = filled;
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      const std::size_t at = static_cast<std::size_t>(y) * size + x;
      if (before[at] != 0) continue;
      int sum[3] = {0, 0, 0}, count = 0;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx, ny = y + dy;
          if (nx < 0 || ny < 0 || nx >= size || ny >= size) continue;
          const std::size_t n = static_cast<std::size_t>(ny) * size + nx;
          if (before[n] == 0) continue;
          for (int c = 0; c < 3; ++c) sum[c] += tex.rgb[3 * n + c];
          ++count;
        }
      }
      if (count == 0) continue;
      for (int c = 0; c < 3; ++c) tex.rgb[3 * at + c] = static_cast<std::uint8_t>(sum[c] / count);
      filled[at] = 1;
    }
  }
}

}  // namespace

Texture bake_colour_texture(const TriMesh& mesh, const UvAtlas& atlas, const TriMesh& source,
                            const TriangleBvh& source_bvh, std::span<const Rgb8> source_colours) {
  if (atlas.size <= 0 || atlas.corner_uv.size() != mesh.faces.size()) {
    throw std::invalid_argument("bake: the atlas has " + std::to_string(atlas.corner_uv.size()) +
                                " faces, the mesh " + std::to_string(mesh.faces.size()));
  }
  if (source_colours.size() != source.positions.size()) {
    throw std::invalid_argument("bake: " + std::to_string(source_colours.size()) +
                                " colours for a source of " +
                                std::to_string(source.positions.size()) + " vertices");
  }
  check_mesh(mesh);
  Texture out;
  out.width = out.height = atlas.size;
  const std::size_t texels = static_cast<std::size_t>(atlas.size) * atlas.size;
  out.rgb.assign(3 * texels, 0);
  std::vector<std::uint8_t> filled(texels, 0);
  bake_faces(mesh, atlas, source, source_bvh, source_colours, true, out, filled);
  bake_faces(mesh, atlas, source, source_bvh, source_colours, false, out, filled);
  // Edge padding out to the gutter (charts are a gutter apart, and bilinear filtering reaches a
  // texel beyond a chart), then the mean colour everywhere else, so that the mipmaps of a far
  // level stay the avatar's colour.
  for (int ring = 0; ring < std::max(atlas.gutter, 1); ++ring) dilate_once(out, filled);
  double mean[3] = {0.0, 0.0, 0.0};
  std::size_t count = 0;
  for (std::size_t i = 0; i < texels; ++i) {
    if (filled[i] == 0) continue;
    for (int c = 0; c < 3; ++c) mean[c] += out.rgb[3 * i + c];
    ++count;
  }
  if (count == 0) {  // no face covers a texel (all of zero area in the atlas): the source's mean
    for (const Rgb8& c : source_colours) {
      mean[0] += c.r;
      mean[1] += c.g;
      mean[2] += c.b;
    }
    count = std::max<std::size_t>(source_colours.size(), 1);
  }
  for (std::size_t i = 0; i < texels; ++i) {
    if (filled[i] != 0) continue;
    for (int c = 0; c < 3; ++c) {
      out.rgb[3 * i + c] =
          static_cast<std::uint8_t>(std::lround(mean[c] / static_cast<double>(count)));
    }
  }
  return out;
}

std::vector<float> colour_detail_weights(const TriMesh& mesh, const TriMesh& source,
                                         const TriangleBvh& source_bvh,
                                         std::span<const Rgb8> source_colours) {
  if (source_colours.size() != source.positions.size()) {
    throw std::invalid_argument("detail: " + std::to_string(source_colours.size()) +
                                " colours for a source of " +
                                std::to_string(source.positions.size()) + " vertices");
  }
  check_mesh(mesh);
  std::vector<Rgb8> at_vertex(mesh.positions.size());
  std::vector<std::uint8_t> known(mesh.positions.size(), 0);
  std::vector<float> out(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    Vec3d centre = Vec3d::Zero();
    for (const std::uint32_t v : mesh.faces[f]) {
      const Vec3d p = mesh.positions[v].cast<double>();
      centre += p / 3.0;
      if (known[v] == 0) {
        at_vertex[v] = source_colour(p, source, source_bvh, source_colours);
        known[v] = 1;
      }
    }
    const Rgb8 middle = source_colour(centre, source, source_bvh, source_colours);
    double detail = 0.0;
    for (const std::uint32_t v : mesh.faces[f])
      detail = std::max(detail, delta_e76(middle, at_vertex[v]));
    out[f] = static_cast<float>(
        std::clamp(std::sqrt(detail / kDetailUnit), kMinDetailWeight, kMaxDetailWeight));
  }
  return out;
}

Rgb8 sample_gltf_texture(const Texture& texture, const Vec2f& uv) {
  return texture.sample(Vec2f(uv.x(), 1.0f - uv.y()));
}

}  // namespace booth::core
