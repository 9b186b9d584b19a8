// SPDX-License-Identifier: Apache-2.0
#include "booth/core/head_frame.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace booth::core {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr std::size_t kMinVertices = 100;
constexpr std::size_t kSymmetrySamples = 1500;
constexpr int kProfileBins = 200;
// The midline band is this fraction of the head's depth either side of the symmetry plane:
// about 15 mm on an adult head, wide enough for the nose and chin, narrow enough to miss cheeks.
constexpr double kMidlineBand = 0.08;
// The drop that ends the face: the throat is 7-10 cm behind the nose tip, the chin 2-3 cm; a
// quarter of the head's depth (about 5 cm) lies between.
constexpr double kChinFar = 0.25;
// The chin is searched this far (in head depths, about 2 cm) below the nose tip, past the step
// back under the nose.
constexpr double kBelowNose = 0.1;
// The chin is the profile's support point along front - kChinSlope * up: where the profile's
// slope (back per unit down) passes 3, i.e. where the surface turns to within 18 degrees of
// horizontal, the bottom of the chin. A support point, unlike a step between two slices, does
// not depend on the slice height or on how sharp the corner is: the reconstruction's smoothed
// chin spreads the sculpture's one-slice 12.6 mm step over four slices of 6.5-7.5 mm.
constexpr double kChinSlope = 3.0;
// The throat must lie this far (head depths, about 5 mm) behind the chin's line of that slope:
// on a sphere or an ellipsoid the support point runs into the throat, on the bundled head (the
// sculpture and its reconstruction) the throat is 14-16 mm behind.
constexpr double kChinStep = 0.025;
// The symmetry's nearest-vertex cell, in head depths (about 4 mm): mirrored vertices farther than
// this from the mesh count as this far, so holes and hair do not dominate the fit.
constexpr double kSymmetryCell = 0.02;
// The symmetry's nearest points are the vertices thinned to one per voxel of this fraction of a
// cell (about 1.4 mm): 25-40k points on a head whatever the mesh's density; the nearest distance
// they give is at most 1.2 mm (half the voxel's diagonal) more than the vertices', the same for
// every candidate plane.
constexpr double kNearSpacing = 1.0 / 3.0;

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string fmt(const Vec3d& v) {
  return "(" + fmt(v.x()) + ", " + fmt(v.y()) + ", " + fmt(v.z()) + ")";
}

double angle_deg(const Vec3d& a, const Vec3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) / kDeg;
}

// Nearest vertex within one cell, on a uniform grid of cell size `cell`.
class Grid {
 public:
  Grid(const std::vector<Vec3d>& pts, double cell) : pts_(pts), cell_(cell) {
    lo_ = pts.front();
    for (const Vec3d& p : pts) lo_ = lo_.cwiseMin(p);
    lo_ -= Vec3d::Constant(2.0 * cell);
    std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;
    keyed.reserve(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) {
      keyed.emplace_back(key(pts[i]), static_cast<std::uint32_t>(i));
    }
    std::sort(keyed.begin(), keyed.end());
    order_.reserve(keyed.size());
    for (std::size_t i = 0; i < keyed.size(); ++i) {
      order_.push_back(keyed[i].second);
      auto [it, fresh] = ranges_.try_emplace(keyed[i].first, static_cast<std::uint32_t>(i),
                                             static_cast<std::uint32_t>(i + 1));
      if (!fresh) it->second.second = static_cast<std::uint32_t>(i + 1);
    }
  }

  // Squared distance to the nearest vertex if it is within one cell, and its index.
  std::optional<std::pair<double, std::uint32_t>> nearest(const Vec3d& q) const {
    const Vec3d c = (q - lo_) / cell_;
    if ((c.array() < 1.0).any() || (c.array() > 2.0e6).any()) return std::nullopt;
    const auto ix = static_cast<std::int64_t>(c.x());
    const auto iy = static_cast<std::int64_t>(c.y());
    const auto iz = static_cast<std::int64_t>(c.z());
    double best = cell_ * cell_;
    std::optional<std::pair<double, std::uint32_t>> out;
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = ranges_.find(pack(ix + dx, iy + dy, iz + dz));
          if (it == ranges_.end()) continue;
          for (std::uint32_t k = it->second.first; k < it->second.second; ++k) {
            const double d2 = (pts_[order_[k]] - q).squaredNorm();
            if (d2 < best) {
              best = d2;
              out = std::make_pair(d2, order_[k]);
            }
          }
        }
      }
    }
    return out;
  }

 private:
  static std::uint64_t pack(std::int64_t x, std::int64_t y, std::int64_t z) {
    return (static_cast<std::uint64_t>(x) << 42) | (static_cast<std::uint64_t>(y) << 21) |
           static_cast<std::uint64_t>(z);
  }
  std::uint64_t key(const Vec3d& p) const {
    const Vec3d c = (p - lo_) / cell_;
    return pack(static_cast<std::int64_t>(c.x()), static_cast<std::int64_t>(c.y()),
                static_cast<std::int64_t>(c.z()));
  }

  const std::vector<Vec3d>& pts_;
  double cell_;
  Vec3d lo_;
  std::vector<std::uint32_t> order_;
  std::unordered_map<std::uint64_t, std::pair<std::uint32_t, std::uint32_t>> ranges_;
};

// A plane n . p = d.
struct SymPlane {
  Vec3d n;
  double d = 0.0;
};

Vec3d mirror(const SymPlane& s, const Vec3d& p) {
  return p - 2.0 * (s.n.dot(p) - s.d) * s.n;
}

// Mean squared distance of the mirrored samples to the mesh, each truncated at one cell.
double mirror_cost(const Grid& grid, const std::vector<Vec3d>& samples, const SymPlane& s,
                   double cell) {
  double sum = 0.0;
  for (const Vec3d& p : samples) {
    const auto nn = grid.nearest(mirror(s, p));
    sum += nn ? nn->first : cell * cell;
  }
  return sum / static_cast<double>(samples.size());
}

// The plane with normal n through the mirrored pairs' midpoints: a few steps from the samples'
// centroid settle the offset for a fixed normal.
SymPlane fit_offset(const Grid& grid, const std::vector<Vec3d>& pts,
                    const std::vector<Vec3d>& samples, Vec3d n, double d0) {
  SymPlane s{n, d0};
  for (int iter = 0; iter < 2; ++iter) {
    double sum = 0.0;
    std::size_t count = 0;
    for (const Vec3d& p : samples) {
      const auto nn = grid.nearest(mirror(s, p));
      if (!nn) continue;
      sum += n.dot(0.5 * (p + pts[nn->second]));
      ++count;
    }
    if (count == 0) break;
    s.d = sum / static_cast<double>(count);
  }
  return s;
}

// The symmetry plane's normal as left0 turned by yaw about up0, then by roll about front0; each
// angle searched in turn on the truncated mirror cost (coarse 3 degree steps for yaw, then 0.25
// degree steps around the best of each). A pairwise ICP update of the normal was tried first: on
// a head, which is close to an ellipsoid and so nearly mirror-symmetric about many planes, it
// drifted 13 degrees in roll on the bundled scan.
SymPlane search_plane(const Grid& grid, const std::vector<Vec3d>& pts,
                      const std::vector<Vec3d>& samples, const Vec3d& up0, const Vec3d& front0,
                      const Vec3d& left0, double cell, double max_yaw_deg,
                      const SymPlane* start = nullptr) {
  Vec3d centroid = Vec3d::Zero();
  for (const Vec3d& p : samples) centroid += p;
  centroid /= static_cast<double>(samples.size());
  auto plane_at = [&](double yaw, double roll) {
    const Vec3d n =
        Eigen::AngleAxisd(roll * kDeg, front0) * (Eigen::AngleAxisd(yaw * kDeg, up0) * left0);
    return fit_offset(grid, pts, samples, n, n.dot(centroid));
  };
  auto cost = [&](double yaw, double roll) {
    return mirror_cost(grid, samples, plane_at(yaw, roll), cell);
  };
  double yaw = 0.0, roll = 0.0;
  if (start != nullptr) {
    // Back to angles: the roll about front0 keeps the normal's front0 component.
    yaw = std::asin(std::clamp(-start->n.dot(front0), -1.0, 1.0)) / kDeg;
    roll = std::atan2(start->n.dot(up0), start->n.dot(left0)) / kDeg;
  } else {
    double best = std::numeric_limits<double>::infinity();
    for (double y = -max_yaw_deg; y <= max_yaw_deg + 1e-9; y += 3.0) {
      const double c = cost(y, 0.0);
      if (c < best) {
        best = c;
        yaw = y;
      }
    }
  }
  auto line_search = [&](double& angle, double span, bool is_yaw) {
    double best = std::numeric_limits<double>::infinity();
    double at = angle;
    for (double a = angle - span; a <= angle + span + 1e-9; a += 0.25) {
      const double c = is_yaw ? cost(a, roll) : cost(yaw, a);
      if (c < best) {
        best = c;
        at = a;
      }
    }
    angle = at;
  };
  for (int round = 0; round < 2; ++round) {
    line_search(yaw, 3.0, true);
    line_search(roll, round == 0 ? 10.0 : 2.0, false);
  }
  line_search(yaw, 1.0, true);
  return plane_at(yaw, roll);
}

std::vector<Vec3d> stride_sample(const std::vector<Vec3d>& pts, std::size_t n) {
  std::vector<Vec3d> out;
  const std::size_t step = std::max<std::size_t>(1, pts.size() / n);
  for (std::size_t i = 0; i < pts.size(); i += step) out.push_back(pts[i]);
  return out;
}

// One point per voxel of size `size` (the first in the input's order): the symmetry's nearest
// points, so that its cost does not grow with the mesh's density.
std::vector<Vec3d> voxel_sample(const std::vector<Vec3d>& pts, double size) {
  Vec3d lo = pts.front();
  for (const Vec3d& p : pts) lo = lo.cwiseMin(p);
  std::unordered_map<std::uint64_t, std::uint32_t> seen;
  seen.reserve(pts.size() / 4);
  std::vector<Vec3d> out;
  for (const Vec3d& p : pts) {
    const Eigen::Array3d c = (p - lo).array() / size;
    const auto key = (static_cast<std::uint64_t>(c.x()) << 42) |
                     (static_cast<std::uint64_t>(c.y()) << 21) | static_cast<std::uint64_t>(c.z());
    if (seen.try_emplace(key, 0).second) out.push_back(p);
  }
  return out;
}

struct Axes {
  Vec3d up, front, left;
  double plane_d = 0.0;  // left . p on the symmetry plane
};

// The axes from the symmetry plane's normal and the hint: up keeps the hint's nod.
Axes axes_from_plane(const SymPlane& s, const Vec3d& up0, const Vec3d& left0) {
  Axes a;
  a.left = s.n;
  a.plane_d = s.d;
  if (a.left.dot(left0) < 0.0) {
    a.left = -a.left;
    a.plane_d = -a.plane_d;
  }
  a.up = (up0 - up0.dot(a.left) * a.left).normalized();
  a.front = a.left.cross(a.up);
  return a;
}

// The head's front-to-back depth: the deepest slice across up in the top 40% of the mesh (the
// head, above any shoulders).
double head_depth(const std::vector<Vec3d>& pts, const Vec3d& up, const Vec3d& front) {
  double hmin = std::numeric_limits<double>::infinity();
  double hmax = -hmin;
  for (const Vec3d& p : pts) {
    hmin = std::min(hmin, p.dot(up));
    hmax = std::max(hmax, p.dot(up));
  }
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> fmin(kProfileBins, inf), fmax(kProfileBins, -inf);
  const double bin_h = (hmax - hmin) / kProfileBins;
  for (const Vec3d& p : pts) {
    const auto b = static_cast<std::size_t>(
        std::clamp(static_cast<int>((p.dot(up) - hmin) / bin_h), 0, kProfileBins - 1));
    fmin[b] = std::min(fmin[b], p.dot(front));
    fmax[b] = std::max(fmax[b], p.dot(front));
  }
  double depth = 0.0;
  for (std::size_t b = kProfileBins * 6 / 10; b < kProfileBins; ++b) {
    if (fmax[b] >= fmin[b]) depth = std::max(depth, fmax[b] - fmin[b]);
  }
  return depth;
}

struct Landmarks {
  Vec3d crown, chin, nose;
  double depth = 0.0;  // the head's front-to-back depth
};

// Steps 3 of the header: the midline profile, nose tip and chin; crown the highest vertex.
Landmarks find_landmarks(const std::vector<Vec3d>& pts, const std::vector<Face>& faces,
                         const Axes& ax) {
  double hmin = std::numeric_limits<double>::infinity();
  double hmax = -hmin;
  std::size_t crown = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double h = pts[i].dot(ax.up);
    hmin = std::min(hmin, h);
    if (h > hmax) {
      hmax = h;
      crown = i;
    }
  }
  const double bin_h = (hmax - hmin) / kProfileBins;
  auto bin_of = [&](double h) {
    return std::clamp(static_cast<int>((h - hmin) / bin_h), 0, kProfileBins - 1);
  };
  const double inf = std::numeric_limits<double>::infinity();
  const double depth = head_depth(pts, ax.up, ax.front);
  const double band = kMidlineBand * depth;
  std::vector<double> mid(kProfileBins, -inf);
  std::vector<Vec3d> mid_pt(kProfileBins, Vec3d::Zero());
  auto offer = [&](const Vec3d& p, int b) {
    const auto u = static_cast<std::size_t>(b);
    const double f = p.dot(ax.front);
    if (f > mid[u]) {
      mid[u] = f;
      mid_pt[u] = p;
    }
  };
  for (const Vec3d& p : pts) {
    if (std::abs(p.dot(ax.left) - ax.plane_d) <= band) offer(p, bin_of(p.dot(ax.up)));
  }
  // The mesh's section by the symmetry plane, every segment offered to every slice it spans: on
  // a coarse mesh (edges longer than a slice) a slice may hold no vertex of the face within the
  // band, only some behind it, and the vertices alone would show a throat under the nose.
  for (const Face& f : faces) {
    std::array<double, 3> side{};
    for (int k = 0; k < 3; ++k) side[k] = pts[f[k]].dot(ax.left) - ax.plane_d;
    std::array<Vec3d, 2> seg;
    int n = 0;
    for (int k = 0; k < 3 && n < 2; ++k) {
      const double s0 = side[k], s1 = side[(k + 1) % 3];
      if ((s0 < 0.0) == (s1 < 0.0)) continue;
      const Vec3d& a = pts[f[k]];
      const Vec3d& b = pts[f[(k + 1) % 3]];
      seg[n++] = a + (s0 / (s0 - s1)) * (b - a);
    }
    if (n < 2) continue;
    double h0 = seg[0].dot(ax.up), h1 = seg[1].dot(ax.up);
    if (h0 > h1) {
      std::swap(seg[0], seg[1]);
      std::swap(h0, h1);
    }
    for (int b = bin_of(h0); b <= bin_of(h1); ++b) {
      // The segment clipped to the slice: its front-most point is one of the clipped ends.
      const double lo = std::max(h0, hmin + b * bin_h);
      const double hi = std::min(h1, hmin + (b + 1) * bin_h);
      const double span = h1 - h0;
      for (double h : {lo, hi}) {
        const double t = span > 0.0 ? std::clamp((h - h0) / span, 0.0, 1.0) : 0.0;
        offer(seg[0] + t * (seg[1] - seg[0]), b);
      }
    }
  }
  // The face: from the crown down until the profile is a quarter of the head's depth behind its
  // running maximum (the throat, under the chin), or the mesh ends (a broken-off neck).
  double best = -inf;
  Vec3d nose = Vec3d::Zero();
  int nose_bin = -1;
  int end_bin = 0;
  for (int b = kProfileBins - 1; b >= 0; --b) {
    const auto u = static_cast<std::size_t>(b);
    if (mid[u] == -inf) continue;
    if (nose_bin >= 0 && mid[u] < best - kChinFar * depth) {
      end_bin = b;
      break;
    }
    if (mid[u] > best) {
      best = mid[u];
      nose = mid_pt[u];
      nose_bin = b;
    }
  }
  if (nose_bin < 0) throw HeadFrameError("head frame: no vertex near the symmetry plane");
  // The chin: between the nose's base and the throat, the support point of the profile along
  // front - kChinSlope * up (see kChinSlope). The throat (end_bin, or the mesh's lowest slice when
  // the profile never got that far back) must lie behind that point's line.
  const double nose_h = nose.dot(ax.up);
  auto support = [&](const Vec3d& p) { return p.dot(ax.front) - kChinSlope * p.dot(ax.up); };
  int lowest_bin = end_bin;
  while (lowest_bin < nose_bin && mid[static_cast<std::size_t>(lowest_bin)] == -inf) ++lowest_bin;
  std::optional<Vec3d> chin;
  for (int b = nose_bin; b > lowest_bin; --b) {
    const auto u = static_cast<std::size_t>(b);
    if (mid[u] == -inf || mid_pt[u].dot(ax.up) > nose_h - kBelowNose * depth) continue;
    if (!chin || support(mid_pt[u]) > support(*chin)) chin = mid_pt[u];
  }
  const Vec3d throat = mid_pt[static_cast<std::size_t>(lowest_bin)];
  const double behind = chin ? support(*chin) - support(throat) : 0.0;
  if (!chin || behind < kChinStep * depth) {
    throw HeadFrameError(
        "head frame: no chin: below the nose tip at " + fmt(nose) +
        " the midline profile (the front-most points near the symmetry plane) has no chin: the "
        "throat at " +
        fmt(throat) + " is " + fmt(behind) + " behind the chin's line of slope " + fmt(kChinSlope) +
        ", less than " + fmt(kChinStep * depth) + " (" + fmt(100.0 * kChinStep) +
        "% of the head's depth " + fmt(depth) +
        "); the mesh is not a head facing the viewpoint, or up is wrong (up " + fmt(ax.up) + ")");
  }
  return Landmarks{pts[crown], *chin, nose, depth};
}

}  // namespace

HeadFrameReport head_frame(const TriMesh& mesh, const HeadFrameParams& params) {
  if (mesh.faces.empty()) throw HeadFrameError("head frame: the mesh has no faces");
  if (!(params.max_yaw_deg > 0.0 && params.max_yaw_deg <= 90.0)) {
    throw HeadFrameError("head frame: max_yaw_deg = " + fmt(params.max_yaw_deg) +
                         ": must be in (0, 90]");
  }
  if (!(params.neck_below_chin >= 0.0 && params.neck_below_chin <= 1.0)) {
    throw HeadFrameError("head frame: neck_below_chin = " + fmt(params.neck_below_chin) +
                         ": must be in [0, 1]");
  }
  if (!params.viewpoint.allFinite()) {
    throw HeadFrameError("head frame: viewpoint " + fmt(params.viewpoint) + ": must be finite");
  }
  Vec3d up0 = -Vec3d::UnitY();
  HeadFrameReport report;
  report.up_source = "camera -y (no hint)";
  if (params.up_hint) {
    const Vec3d& h = *params.up_hint;
    if (!h.allFinite() || h.norm() < 1e-12) {
      throw HeadFrameError("head frame: up hint " + fmt(h) + ": must be finite and not zero");
    }
    up0 = h.normalized();
    report.up_source = "hint";
  }

  std::vector<char> used(mesh.positions.size(), 0);
  for (const Face& f : mesh.faces) {
    for (std::uint32_t v : f) {
      if (v >= mesh.positions.size()) {
        throw HeadFrameError("head frame: a face refers to vertex " + std::to_string(v) + " of " +
                             std::to_string(mesh.positions.size()));
      }
      used[v] = 1;
    }
  }
  std::vector<Vec3d> pts;
  std::vector<std::uint32_t> index(mesh.positions.size(), 0);  // mesh vertex -> pts
  Vec3d centroid = Vec3d::Zero();
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    if (used[i] == 0) continue;
    const Vec3d p = mesh.positions[i].cast<double>();
    if (!p.allFinite()) {
      throw HeadFrameError("head frame: vertex " + std::to_string(i) + " is not finite");
    }
    index[i] = static_cast<std::uint32_t>(pts.size());
    pts.push_back(p);
    centroid += p;
  }
  std::vector<Face> faces;
  faces.reserve(mesh.faces.size());
  for (const Face& f : mesh.faces) faces.push_back({index[f[0]], index[f[1]], index[f[2]]});
  report.vertices = pts.size();
  if (pts.size() < kMinVertices) {
    throw HeadFrameError("head frame: the mesh has " + std::to_string(pts.size()) +
                         " referenced vertices: a head needs at least " +
                         std::to_string(kMinVertices));
  }
  centroid /= static_cast<double>(pts.size());
  const Vec3d to_view = params.viewpoint - centroid;
  const Vec3d flat = to_view - to_view.dot(up0) * up0;
  if (flat.norm() < 1e-6 * std::max(1.0, to_view.norm())) {
    throw HeadFrameError("head frame: the viewpoint " + fmt(params.viewpoint) +
                         " is straight along up " + fmt(up0) + " from the mesh's centroid " +
                         fmt(centroid) + ": no front to face");
  }
  const Vec3d front0 = flat.normalized();
  const Vec3d left0 = up0.cross(front0);

  Axes ax{up0, front0, left0, left0.dot(centroid)};
  Landmarks lm;
  if (!params.use_symmetry) {
    lm = find_landmarks(pts, faces, ax);
  } else {
    const double depth = head_depth(pts, up0, front0);
    if (!(depth > 0.0)) {
      throw HeadFrameError("head frame: the mesh has no depth along front " + fmt(front0));
    }
    const double cell = kSymmetryCell * depth;
    const std::vector<Vec3d> near_pts = voxel_sample(pts, kNearSpacing * cell);
    const Grid grid(near_pts, cell);
    const std::vector<Vec3d> samples = stride_sample(pts, kSymmetrySamples);
    SymPlane plane =
        search_plane(grid, near_pts, samples, up0, front0, left0, cell, params.max_yaw_deg);
    ax = axes_from_plane(plane, up0, left0);
    lm = find_landmarks(pts, faces, ax);

    // Step 5: the symmetry of the head alone, above a provisional neck plane.
    const double h_chin = lm.chin.dot(ax.up);
    const double h_neck = h_chin - params.neck_below_chin * (lm.crown.dot(ax.up) - h_chin);
    std::vector<Vec3d> head_pts;
    for (const Vec3d& p : pts) {
      if (p.dot(ax.up) > h_neck) head_pts.push_back(p);
    }
    if (head_pts.size() >= kMinVertices) {
      const std::vector<Vec3d> head_samples = stride_sample(head_pts, kSymmetrySamples);
      plane = search_plane(grid, near_pts, head_samples, up0, front0, left0, cell,
                           params.max_yaw_deg, &plane);
      ax = axes_from_plane(plane, up0, left0);
      lm = find_landmarks(pts, faces, ax);
      report.symmetry_rms = std::sqrt(mirror_cost(grid, head_samples, plane, cell));
    }
  }

  HeadFrame& fr = report.frame;
  fr.up = ax.up;
  fr.front = ax.front;
  fr.left = ax.left;
  fr.crown = lm.crown;
  fr.chin = lm.chin;
  fr.nose_tip = lm.nose;
  fr.height = (lm.crown - lm.chin).dot(ax.up);
  if (!(fr.height > 0.0)) {
    throw HeadFrameError("head frame: the chin " + fmt(lm.chin) + " is not below the crown " +
                         fmt(lm.crown) + " along up " + fmt(ax.up));
  }
  fr.origin = ax.left * ax.plane_d + ax.up * lm.chin.dot(ax.up) + ax.front * lm.nose.dot(ax.front);

  double hmin = std::numeric_limits<double>::infinity();
  for (const Vec3d& p : pts) hmin = std::min(hmin, p.dot(ax.up));
  double h_neck = lm.chin.dot(ax.up) - params.neck_below_chin * fr.height;
  const double lowest = hmin + 0.02 * fr.height;
  if (h_neck < lowest) {
    h_neck = lowest;
    report.neck_clamped = true;
  }
  // The plane's point: the centre of the mesh's section near it, on the symmetry plane.
  double front_sum = 0.0;
  std::size_t near = 0;
  for (const Vec3d& p : pts) {
    const double h = p.dot(ax.up);
    if (h > hmin + 0.01 * fr.height && std::abs(h - h_neck) < 0.02 * fr.height) {
      front_sum += p.dot(ax.front);
      ++near;
    }
    if (h > h_neck) ++report.head_vertices;
  }
  const double front_mid = near > 0 ? front_sum / static_cast<double>(near) : lm.chin.dot(ax.front);
  fr.neck.point = ax.left * ax.plane_d + ax.up * h_neck + ax.front * front_mid;
  fr.neck.normal = -ax.up;

  report.up_change_deg = angle_deg(up0, fr.up);
  report.front_change_deg = angle_deg(front0, fr.front);
  report.symmetry_rms_rel = report.symmetry_rms / fr.height;
  return report;
}

Vec3d to_head_coordinates(const HeadFrame& frame, const Vec3d& p) {
  const Vec3d d = p - frame.origin;
  return Vec3d(d.dot(frame.left), d.dot(frame.up), d.dot(frame.front)) / frame.height;
}

Vec3d from_head_coordinates(const HeadFrame& frame, const Vec3d& q) {
  return frame.origin +
         frame.height * (q.x() * frame.left + q.y() * frame.up + q.z() * frame.front);
}

MaskMapReport map_mask_preset(const TriMesh& mesh, const HeadFrame& frame,
                              const config::MaskFile& preset) {
  if (preset.frame != config::MaskFrame::kHead) {
    throw config::ConfigError(
        "mask preset: not in head coordinates (a preset says frame = \"head\"); a mask file in "
        "the mesh's own coordinates is used as it is");
  }
  MaskMapReport report;
  report.mask.frame = config::MaskFrame::kMesh;
  std::vector<char> used(mesh.positions.size(), 0);
  for (const Face& f : mesh.faces) {
    for (std::uint32_t v : f) {
      if (v < used.size()) used[v] = 1;
    }
  }
  std::vector<Vec3d> q(mesh.positions.size());
  std::vector<char> head(mesh.positions.size(), 0);
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    const Vec3d p = mesh.positions[v].cast<double>();
    head[v] =
        static_cast<char>(used[v] != 0 && (p - frame.neck.point).dot(frame.neck.normal) < 0.0);
    q[v] = to_head_coordinates(frame, p);
  }
  std::vector<char> masked(mesh.positions.size(), 0);
  for (const config::MaskRegion& r : preset.regions) {
    config::MaskRegion out;
    out.name = r.name;
    out.shape = config::RegionShape::kVertices;
    out.a = r.a;
    const Vec3d c(r.center[0], r.center[1], r.center[2]);
    for (std::size_t v = 0; v < q.size(); ++v) {
      if (head[v] == 0) continue;
      const Vec3d d = q[v] - c;
      bool in = false;
      if (r.shape == config::RegionShape::kSphere) {
        in = d.squaredNorm() <= r.radius * r.radius;
      } else if (r.shape == config::RegionShape::kEllipsoid) {
        in = (d.array() / Eigen::Array3d(r.radii[0], r.radii[1], r.radii[2])).square().sum() <= 1.0;
      }
      if (in) {
        out.vertices.push_back(static_cast<std::uint32_t>(v));
        if (masked[v] == 0) {
          masked[v] = 1;
          ++report.masked_vertices;
        }
      }
    }
    report.regions.push_back(MappedRegion{r.name, out.vertices.size()});
    if (!out.vertices.empty()) report.mask.regions.push_back(std::move(out));
  }
  return report;
}

}  // namespace booth::core
