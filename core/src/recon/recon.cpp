// SPDX-License-Identifier: Apache-2.0
#include "booth/core/recon.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <thread>

#include "booth/core/simplify.hpp"  // MemoryBudgetError
#include "recon/colour_volume.hpp"
#include "recon/settings.hpp"
#include "recon/volume.hpp"

namespace booth::core {
namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Clock = std::chrono::steady_clock;

using recon_parts::kBrick;
constexpr int kChunks = 16;  // fixed work split: results do not depend on the thread count
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

double deg(double rad) {
  return rad * 180.0 / std::numbers::pi;
}
double rad(double d) {
  return d * std::numbers::pi / 180.0;
}

// Runs f(chunk) for chunk in [0, chunks) on `threads` threads: the caller's plus threads - 1,
// from `run` when the caller gave one (ReconSettings::run_parallel), else started here and
// joined before returning. Chunk c goes to thread c % threads.
template <class F>
void parallel_chunks(const ReconSettings::ParallelRunner& run, int threads, int chunks,
                     const F& f) {
  threads = std::clamp(threads, 1, chunks);
  if (threads == 1) {
    for (int c = 0; c < chunks; ++c) f(c);
    return;
  }
  auto part = [&f, threads, chunks](int t) {
    for (int c = t; c < chunks; c += threads) f(c);
  };
  if (run) {
    run(threads, part);
    return;
  }
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads - 1));
  for (int t = 1; t < threads; ++t) pool.emplace_back([&part, t] { part(t); });
  part(0);
  for (auto& th : pool) th.join();
}

// Rows [begin, end) of chunk c of n rows.
std::pair<int, int> chunk_rows(int c, int n) {
  return {n * c / kChunks, n * (c + 1) / kChunks};
}

struct Camera {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  [[nodiscard]] Camera scaled(int factor) const {
    return {width / factor, height / factor, fx / factor, fy / factor, cx / factor, cy / factor};
  }
};

// Vertex and normal maps of one pyramid level; x = NaN marks an invalid pixel.
struct Maps {
  Camera cam;
  std::vector<Eigen::Vector3f> vertex, normal;
  void resize(const Camera& c) {
    cam = c;
    vertex.assign(static_cast<std::size_t>(c.width) * c.height, Eigen::Vector3f::Constant(kNaN));
    normal = vertex;
  }
};

// A rotation by angle about the line through c along unit a.
Eigen::Isometry3d rotation_about(const Eigen::Vector3d& a, const Eigen::Vector3d& c, double angle) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(angle, a).toRotationMatrix();
  t.translation() = c - t.linear() * c;
  return t;
}

// First-order twist (omega, v) of a small rigid motion p' = R p + t.
Vec6 twist_of(const Eigen::Isometry3d& d) {
  const Eigen::AngleAxisd aa(d.linear());
  Vec6 x;
  x.head<3>() = aa.axis() * aa.angle();
  x.tail<3>() = d.translation();
  return x;
}

Eigen::Isometry3d exp_twist(const Vec6& x) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d w = x.head<3>();
  const double th = w.norm();
  if (th > 1e-12) t.linear() = Eigen::AngleAxisd(th, w / th).toRotationMatrix();
  t.translation() = x.tail<3>();
  return t;
}

// The turntable prior's information matrix (see recon.hpp): free along the axis rotation's twist.
Mat6 prior_matrix(const ReconSettings& s, const Eigen::Vector3d& a, const Eigen::Vector3d& c,
                  bool with_turn) {
  Vec6 sv;
  sv.head<3>() = a;
  sv.tail<3>() = c.cross(a);
  Vec6 wdiag;
  const double sr = rad(s.prior_sigma_rot_deg), st = s.prior_sigma_trans_m;
  wdiag << 1 / (sr * sr), 1 / (sr * sr), 1 / (sr * sr), 1 / (st * st), 1 / (st * st), 1 / (st * st);
  const Mat6 w = wdiag.asDiagonal();
  const Vec6 ws = w * sv;
  const double sws = sv.dot(ws);
  Mat6 q = w - ws * ws.transpose() / sws;
  if (with_turn && s.prior_sigma_turn_deg > 0) {
    // The turn's deviation from the predicted step: phi = s^T W xi / s^T W s.
    const double st2 = rad(s.prior_sigma_turn_deg) * rad(s.prior_sigma_turn_deg);
    q += ws * ws.transpose() / (sws * sws * st2);
  }
  return s.prior_sigma_data_m * s.prior_sigma_data_m * q;
}

using recon_parts::bricks_per_side;
using recon_parts::colour_bricks;
using recon_parts::colour_bytes;
using recon_parts::tracking_factor;
using recon_parts::validate;
using recon_parts::volume_bytes;

}  // namespace

struct Reconstructor::Impl {
  ReconSettings s;
  int n = 0;               // volume resolution
  int nb = 0;              // bricks per side
  Eigen::Vector3d origin;  // corner of voxel (0,0,0)
  std::vector<std::int16_t> tsdf;
  std::vector<std::uint16_t> weight;
  std::vector<std::uint8_t> brick_seen;   // ever integrated
  std::vector<std::uint8_t> brick_touch;  // this frame
  std::vector<std::uint32_t> brick_list;
  std::unique_ptr<recon_parts::ColourVolume> colour;  // fuse_colour only

  // Per-frame buffers, sized at the first frame.
  Camera full, track;
  int factor = 1;
  std::vector<std::uint16_t> cropped;         // full resolution, cropped raw depth (mm)
  std::vector<float> track_raw, track_depth;  // tracking resolution, metres (0 = none)
  std::vector<float> level_depth[4];
  Maps source[4], model[4], keyframe[4];
  std::vector<float> spatial_lut;
  std::vector<float> range_lut;  // by |dz| in 0.1 mm

  // State.
  std::vector<Eigen::Isometry3d> poses;
  std::vector<double> turns;  // accumulated turn of each frame (degrees, signed)
  Eigen::Isometry3d last_good = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d model_pose = Eigen::Isometry3d::Identity();  // pose of the model maps
  bool model_valid = false;
  double turn = 0.0;           // signed radians about axis_a
  std::vector<double> recent;  // recent per-frame turn increments (radians)
  Eigen::Vector3d axis_a, axis_c;
  bool axis_fixed = false;
  ReconReport rep;

  explicit Impl(const ReconSettings& settings) : s(settings) {
    validate(s);
    const std::size_t vb = volume_bytes(s) + colour_bytes(s);
    if (s.memory_budget_bytes != 0 && vb > s.memory_budget_bytes) {
      throw MemoryBudgetError("reconstruction: a " + std::to_string(s.volume_resolution) +
                              "^3 volume" + (s.fuse_colour ? " with its colour" : "") + " needs " +
                              std::to_string(vb) + " bytes (" + std::to_string(vb >> 20) +
                              " MiB), over the memory budget of " +
                              std::to_string(s.memory_budget_bytes) + " bytes (" +
                              std::to_string(s.memory_budget_bytes >> 20) + " MiB)");
    }
    n = s.volume_resolution;
    nb = (n + kBrick - 1) / kBrick;
    origin = s.volume_center_m - Eigen::Vector3d::Constant(0.5 * n * s.voxel_size_m);
    const std::size_t voxels = static_cast<std::size_t>(n) * n * n;
    tsdf.assign(voxels, 32767);
    weight.assign(voxels, 0);
    const std::size_t bricks = static_cast<std::size_t>(nb) * nb * nb;
    brick_seen.assign(bricks, 0);
    brick_touch.assign(bricks, 0);
    brick_list.reserve(bricks);
    if (s.fuse_colour) {
      colour = std::make_unique<recon_parts::ColourVolume>(n, nb, origin, s.voxel_size_m,
                                                           colour_bricks(s), s);
      rep.colour_bytes = colour_bytes(s);
    }
    axis_a = s.axis_direction.normalized();
    axis_c = s.axis_point_m;
    rep.volume_bytes = volume_bytes(s);
    rep.volume_resolution = n;
    rep.voxel_size_m = s.voxel_size_m;
  }

  [[nodiscard]] std::size_t index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * n + y) * n + x;
  }

  void setup(const DepthImage& f) {
    full = {f.width, f.height, f.fx, f.fy, f.cx, f.cy};
    factor = tracking_factor(s, f.width);
    track = full.scaled(factor);
    const std::size_t need = memory_bytes_for(s, f.width, f.height);
    if (s.memory_budget_bytes != 0 && need > s.memory_budget_bytes) {
      throw MemoryBudgetError(
          "reconstruction: " + std::to_string(f.width) + "x" + std::to_string(f.height) +
          " frames need " + std::to_string(need) + " bytes (" + std::to_string(need >> 20) +
          " MiB), over the memory budget of " + std::to_string(s.memory_budget_bytes) + " bytes");
    }
    cropped.assign(static_cast<std::size_t>(f.width) * f.height, 0);
    const std::size_t tp = static_cast<std::size_t>(track.width) * track.height;
    track_raw.assign(tp, 0.0f);
    track_depth.assign(tp, 0.0f);
    for (int l = 0; l < s.pyramid_levels; ++l) {
      const Camera c = track.scaled(1 << l);
      level_depth[l].assign(static_cast<std::size_t>(c.width) * c.height, 0.0f);
      source[l].resize(c);
      model[l].resize(c);
      keyframe[l].resize(c);
    }
    const int r = s.bilateral_radius_px;
    spatial_lut.resize(static_cast<std::size_t>((2 * r + 1) * (2 * r + 1)));
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        spatial_lut[static_cast<std::size_t>((dy + r) * (2 * r + 1) + dx + r)] = static_cast<float>(
            std::exp(-(dx * dx + dy * dy) / (2 * s.bilateral_sigma_px * s.bilateral_sigma_px)));
      }
    }
    const int range_n = static_cast<int>(std::ceil(s.bilateral_sigma_depth_m * 3 / 1e-4)) + 1;
    range_lut.resize(static_cast<std::size_t>(range_n));
    for (int i = 0; i < range_n; ++i) {
      const double dz = i * 1e-4;
      range_lut[static_cast<std::size_t>(i)] = static_cast<float>(
          std::exp(-dz * dz / (2 * s.bilateral_sigma_depth_m * s.bilateral_sigma_depth_m)));
    }
    rep.memory_bytes = need;
  }

  static std::size_t memory_bytes_for(const ReconSettings& s, int width, int height) {
    const std::size_t nbs = static_cast<std::size_t>((s.volume_resolution + kBrick - 1) / kBrick);
    std::size_t b = volume_bytes(s) + colour_bytes(s) + nbs * nbs * nbs * (2 + 4);
    if (s.fuse_colour) b += static_cast<std::size_t>(width) * height * 4;  // colour's own depth
    const int f = tracking_factor(s, width);
    const std::size_t tp = static_cast<std::size_t>(width / f) * (height / f);
    b += static_cast<std::size_t>(width) * height * 2 + tp * 8;
    std::size_t lv = 0;
    for (int l = 0; l < s.pyramid_levels; ++l) lv += tp >> (2 * l);
    b += lv * (4 + 4 * 12);  // depth + source and model maps (vertex + normal, 12 B each)
    b += lv * 24;            // keyframe pyramid (vertex + normal)
    return b;
  }

  // 1-2: crop (full resolution) and the filtered tracking depth.
  void preprocess(const DepthImage& f) {
    const double zmin = s.min_depth_m, zmax = s.max_depth_m;
    const Eigen::Vector3d cc = s.crop_center_m;
    const double r2 = s.crop_radius_m * s.crop_radius_m;
    parallel_chunks(s.run_parallel, s.threads, kChunks, [&](int c) {
      const auto [v0, v1] = chunk_rows(c, full.height);
      for (int v = v0; v < v1; ++v) {
        for (int u = 0; u < full.width; ++u) {
          const std::size_t i = static_cast<std::size_t>(v) * full.width + u;
          const std::uint16_t d = f.depth_mm[i];
          std::uint16_t out = 0;
          const double z = d * 1e-3;
          if (d != 0 && z >= zmin && z <= zmax) {
            const double x = (u - full.cx) * z / full.fx - cc.x();
            const double y = (v - full.cy) * z / full.fy - cc.y();
            const double dz = z - cc.z();
            const bool in = s.crop_shape == CropShape::kCylinder
                                ? x * x + dz * dz <= r2
                                : std::abs(x) <= s.crop_radius_m && std::abs(dz) <= s.crop_radius_m;
            if (in && std::abs(y) <= s.crop_half_height_m) out = d;
          }
          cropped[i] = out;
        }
      }
    });
    // Subsample to the tracking resolution, then the bilateral filter there.
    for (int v = 0; v < track.height; ++v) {
      for (int u = 0; u < track.width; ++u) {
        track_raw[static_cast<std::size_t>(v) * track.width + u] =
            cropped[static_cast<std::size_t>(v * factor) * full.width + u * factor] * 1e-3f;
      }
    }
    const int r = s.bilateral_radius_px;
    const int w = track.width, h = track.height;
    const auto range_n = static_cast<int>(range_lut.size());
    parallel_chunks(s.run_parallel, s.threads, kChunks, [&](int c) {
      const auto [v0, v1] = chunk_rows(c, h);
      for (int v = v0; v < v1; ++v) {
        for (int u = 0; u < w; ++u) {
          const float z0 = track_raw[static_cast<std::size_t>(v) * w + u];
          float out = 0.0f;
          if (z0 > 0.0f && r > 0) {
            float sum = 0.0f, sw = 0.0f;
            for (int dy = -r; dy <= r; ++dy) {
              const int y = v + dy;
              if (y < 0 || y >= h) continue;
              for (int dx = -r; dx <= r; ++dx) {
                const int x = u + dx;
                if (x < 0 || x >= w) continue;
                const float z = track_raw[static_cast<std::size_t>(y) * w + x];
                if (z <= 0.0f) continue;
                const int k = static_cast<int>(std::abs(z - z0) * 1e4f);
                if (k >= range_n) continue;
                const float wt =
                    spatial_lut[static_cast<std::size_t>((dy + r) * (2 * r + 1) + dx + r)] *
                    range_lut[static_cast<std::size_t>(k)];
                sum += wt * z;
                sw += wt;
              }
            }
            out = sum / sw;
          } else if (z0 > 0.0f) {
            out = z0;
          }
          track_depth[static_cast<std::size_t>(v) * w + u] = out;
        }
      }
    });
    // Pyramid by subsampling (pixel (u, v) of level l is pixel (2u, 2v) of level l - 1, so
    // cx and cy halve with fx and fy).
    level_depth[0] = track_depth;
    for (int l = 1; l < s.pyramid_levels; ++l) {
      const Camera& c = source[l].cam;
      const Camera& p = source[l - 1].cam;
      for (int v = 0; v < c.height; ++v) {
        for (int u = 0; u < c.width; ++u) {
          level_depth[l][static_cast<std::size_t>(v) * c.width + u] =
              level_depth[l - 1][static_cast<std::size_t>(2 * v) * p.width + 2 * u];
        }
      }
    }
    for (int l = 0; l < s.pyramid_levels; ++l) compute_maps(level_depth[l], source[l]);
  }

  // Vertex map from depth, normals from central differences (camera frame, toward the camera).
  void compute_maps(const std::vector<float>& depth, Maps& m) const {
    const Camera& c = m.cam;
    for (int v = 0; v < c.height; ++v) {
      for (int u = 0; u < c.width; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * c.width + u;
        const float z = depth[i];
        m.vertex[i] = z > 0.0f ? Eigen::Vector3f(static_cast<float>((u - c.cx) / c.fx) * z,
                                                 static_cast<float>((v - c.cy) / c.fy) * z, z)
                               : Eigen::Vector3f::Constant(kNaN);
      }
    }
    const float max_jump = 0.02f;
    for (int v = 0; v < c.height; ++v) {
      for (int u = 0; u < c.width; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * c.width + u;
        m.normal[i] = Eigen::Vector3f::Constant(kNaN);
        if (u == 0 || v == 0 || u == c.width - 1 || v == c.height - 1) continue;
        const Eigen::Vector3f& p = m.vertex[i];
        if (std::isnan(p.x())) continue;
        const Eigen::Vector3f& l = m.vertex[i - 1];
        const Eigen::Vector3f& r = m.vertex[i + 1];
        const Eigen::Vector3f& t = m.vertex[i - static_cast<std::size_t>(c.width)];
        const Eigen::Vector3f& b = m.vertex[i + static_cast<std::size_t>(c.width)];
        if (std::isnan(l.x()) || std::isnan(r.x()) || std::isnan(t.x()) || std::isnan(b.x()))
          continue;
        if (std::abs(l.z() - r.z()) > max_jump || std::abs(t.z() - b.z()) > max_jump) continue;
        Eigen::Vector3f nrm = (r - l).cross(b - t);
        const float len = nrm.norm();
        if (len <= 0.0f) continue;
        nrm /= len;
        if (nrm.dot(p) > 0.0f) nrm = -nrm;
        m.normal[i] = nrm;
      }
    }
  }

  // TSDF at voxel coordinates (nearest), or nullopt-like: returns false when unobserved.
  [[nodiscard]] bool nearest(const Eigen::Vector3d& g, float& f) const {
    const int x = static_cast<int>(g.x()), y = static_cast<int>(g.y()), z = static_cast<int>(g.z());
    if (g.x() < 0 || g.y() < 0 || g.z() < 0 || x >= n || y >= n || z >= n) return false;
    const std::size_t i = index(x, y, z);
    if (weight[i] == 0) return false;
    f = tsdf[i] * (1.0f / 32767.0f);
    return true;
  }

  // Trilinear TSDF at voxel coordinates g (voxel centres at integer + 0.5); false when any of the
  // 8 neighbours is unobserved or outside.
  [[nodiscard]] bool trilinear(const Eigen::Vector3d& g, float& f) const {
    const double gx = g.x() - 0.5, gy = g.y() - 0.5, gz = g.z() - 0.5;
    const int x = static_cast<int>(std::floor(gx)), y = static_cast<int>(std::floor(gy)),
              z = static_cast<int>(std::floor(gz));
    if (x < 0 || y < 0 || z < 0 || x + 1 >= n || y + 1 >= n || z + 1 >= n) return false;
    const float fx = static_cast<float>(gx - x), fy = static_cast<float>(gy - y),
                fz = static_cast<float>(gz - z);
    float acc = 0.0f;
    for (int k = 0; k < 8; ++k) {
      const int dx = k & 1, dy = (k >> 1) & 1, dz = (k >> 2) & 1;
      const std::size_t i = index(x + dx, y + dy, z + dz);
      if (weight[i] == 0) return false;
      const float w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * (dz ? fz : 1 - fz);
      acc += w * tsdf[i];
    }
    f = acc * (1.0f / 32767.0f);
    return true;
  }

  // The TSDF at voxel coordinates g for the raycast: 2 and the trilinear value where all 8
  // neighbours are observed, 1 and the nearest voxel's value where only that one is (the fringe of
  // the observed band), 0 when the nearest voxel is unobserved.
  [[nodiscard]] int sample(const Eigen::Vector3d& g, float& f) const {
    if (!nearest(g, f)) return 0;
    if (f < 1.0f) {
      float ft = 0.0f;
      if (trilinear(g, ft)) {
        f = ft;
        return 2;
      }
    }
    return 1;
  }

  // Raycast of the volume from pose into m (reference-frame vertices and normals).
  // The surface's normal at p (metres): the TSDF's central differences a voxel either way,
  // normalised; false where a neighbour is unobserved or the gradient vanishes.
  bool surface_normal(const Eigen::Vector3d& p, Eigen::Vector3f& out) {
    const Eigen::Vector3d gp = (p - origin) / s.voxel_size_m;
    float gxp, gxm, gyp, gym, gzp, gzm;
    if (!(trilinear(gp + Eigen::Vector3d(1, 0, 0), gxp) &&
          trilinear(gp - Eigen::Vector3d(1, 0, 0), gxm) &&
          trilinear(gp + Eigen::Vector3d(0, 1, 0), gyp) &&
          trilinear(gp - Eigen::Vector3d(0, 1, 0), gym) &&
          trilinear(gp + Eigen::Vector3d(0, 0, 1), gzp) &&
          trilinear(gp - Eigen::Vector3d(0, 0, 1), gzm))) {
      return false;
    }
    const Eigen::Vector3f nrm(gxp - gxm, gyp - gym, gzp - gzm);
    const float len = nrm.norm();
    if (!(len > 0.0f)) return false;
    out = nrm / len;
    return true;
  }

  void raycast(const Eigen::Isometry3d& pose, Maps& m) {
    const Camera& c = m.cam;
    const double vs = s.voxel_size_m, tr = s.truncation_m;
    const Eigen::Vector3d o = pose.translation();
    const Eigen::Matrix3d rot = pose.linear();
    const Eigen::Vector3d lo = origin, hi = origin + Eigen::Vector3d::Constant(n * vs);
    parallel_chunks(s.run_parallel, s.threads, kChunks, [&](int ch) {
      const auto [v0, v1] = chunk_rows(ch, c.height);
      for (int v = v0; v < v1; ++v) {
        for (int u = 0; u < c.width; ++u) {
          const std::size_t i = static_cast<std::size_t>(v) * c.width + u;
          m.vertex[i] = Eigen::Vector3f::Constant(kNaN);
          m.normal[i] = Eigen::Vector3f::Constant(kNaN);
          const Eigen::Vector3d dc((u - c.cx) / c.fx, (v - c.cy) / c.fy, 1.0);
          const double zscale = dc.norm();  // ray length per metre of depth
          const Eigen::Vector3d d = rot * (dc / zscale);
          double t0 = s.min_depth_m * zscale, t1 = s.max_depth_m * zscale;
          for (int a = 0; a < 3; ++a) {
            if (std::abs(d[a]) < 1e-12) {
              if (o[a] < lo[a] || o[a] > hi[a]) t1 = -1;
              continue;
            }
            double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
            if (ta > tb) std::swap(ta, tb);
            t0 = std::max(t0, ta);
            t1 = std::min(t1, tb);
          }
          if (t0 >= t1) continue;
          double t = t0 + 1e-6;
          float fprev = 0.0f;
          bool prev_ok = false;
          int prev_kind = 0;
          bool fine = false;  // stepping one voxel through unobserved space after a rewind
          double tprev = t;
          while (t < t1) {
            const Eigen::Vector3d g = (o + t * d - origin) / vs;
            float fc = 0.0f;
            const int kind = sample(g, fc);
            const bool ok = kind != 0;
            if (ok && !prev_ok && fc < 0.0f && !fine && t > t0 + tr) {
              // A stride through unobserved space landed behind the surface: the thin observed
              // band in front of it may lie in between. Go back and walk it voxel by voxel.
              t = tprev + vs;
              fine = true;
              continue;
            }
            if (ok && prev_ok && fprev > 0.0f && fc < 0.0f) {
              // The crossing, interpolated between the two samples that found it. Detecting it with
              // nearest-voxel values and then re-sampling the same points trilinearly (half a voxel
              // apart) lost the bracket on most rays through a one-frame volume at 640x480.
              if (kind != 2 || prev_kind != 2) break;
              const double ts = tprev + (t - tprev) * fprev / (fprev - fc);
              const Eigen::Vector3d p = o + ts * d;
              Eigen::Vector3f nrm;
              if (surface_normal(p, nrm)) {
                m.vertex[i] = p.cast<float>();
                m.normal[i] = nrm;
              }
              break;
            }
            if (ok && prev_ok && fprev < 0.0f && fc > 0.0f) break;  // back face: stop
            tprev = t;
            fprev = fc;
            prev_ok = ok;
            prev_kind = kind;
            if (!ok) {
              t += fine ? vs : tr;
            } else {
              if (fc > 0.0f) fine = false;
              t += std::max(vs, 0.8 * std::abs(fc) * tr);
            }
          }
        }
      }
    });
    for (int l = 1; l < s.pyramid_levels; ++l) {
      const Camera& cl = model[l].cam;
      const Camera& cp = model[l - 1].cam;
      for (int v = 0; v < cl.height; ++v) {
        for (int u = 0; u < cl.width; ++u) {
          const std::size_t i = static_cast<std::size_t>(v) * cl.width + u;
          const std::size_t j = static_cast<std::size_t>(2 * v) * cp.width + 2 * u;
          model[l].vertex[i] = model[l - 1].vertex[j];
          model[l].normal[i] = model[l - 1].normal[j];
        }
      }
    }
  }

  struct IcpResult {
    Eigen::Isometry3d pose;
    int inliers = 0;
    int valid = 0;
    double rms = 0.0;
  };

  // Projective point-to-plane ICP of source against target maps (reference frame, seen from
  // target_pose), from `init`, with the prior H_p (xi from `prior_center`).
  IcpResult icp(const Maps* src, const Maps* tgt, int levels, const Eigen::Isometry3d& target_pose,
                const Eigen::Isometry3d& init, const Eigen::Isometry3d& prior_center,
                const Mat6& hp) const {
    Eigen::Isometry3d pose = init;
    const Eigen::Isometry3d tinv = target_pose.inverse();
    const double cos_max = std::cos(rad(s.icp_max_normal_deg));
    IcpResult res;
    for (int l = levels - 1; l >= 0; --l) {
      const Maps& sm = src[l];
      const Maps& tm = tgt[l];
      const Camera& c = tm.cam;
      const double dmax = s.icp_max_distance_m * (1 << l);
      const auto huber = static_cast<float>(2.0 * s.prior_sigma_data_m * (1 << l));
      for (int it = 0; it < s.iterations[l]; ++it) {
        struct Acc {
          Mat6 h = Mat6::Zero();
          Vec6 g = Vec6::Zero();
          double r2 = 0;
          int count = 0, valid = 0;
        };
        std::array<Acc, kChunks> acc;
        const Eigen::Matrix3f rf = pose.linear().cast<float>();
        const Eigen::Vector3f tf = pose.translation().cast<float>();
        const Eigen::Isometry3d rel = tinv * pose;  // source camera -> target camera
        const Eigen::Matrix3f rr = rel.linear().cast<float>();
        const Eigen::Vector3f rt = rel.translation().cast<float>();
        parallel_chunks(s.run_parallel, s.threads, kChunks, [&](int ch) {
          Acc& a = acc[static_cast<std::size_t>(ch)];
          // Accumulate in float per row, in double per chunk.
          const auto [v0, v1] = chunk_rows(ch, sm.cam.height);
          for (int v = v0; v < v1; ++v) {
            Eigen::Matrix<float, 6, 6> hr = Eigen::Matrix<float, 6, 6>::Zero();
            Eigen::Matrix<float, 6, 1> gr = Eigen::Matrix<float, 6, 1>::Zero();
            for (int u = 0; u < sm.cam.width; ++u) {
              const std::size_t i = static_cast<std::size_t>(v) * sm.cam.width + u;
              const Eigen::Vector3f& vs = sm.vertex[i];
              const Eigen::Vector3f& ns = sm.normal[i];
              if (std::isnan(ns.x())) continue;
              ++a.valid;
              const Eigen::Vector3f q = rr * vs + rt;
              if (q.z() <= 0.0f) continue;
              const int tu = static_cast<int>(std::lround(c.fx * q.x() / q.z() + c.cx));
              const int tv = static_cast<int>(std::lround(c.fy * q.y() / q.z() + c.cy));
              if (tu < 0 || tv < 0 || tu >= c.width || tv >= c.height) continue;
              const std::size_t j = static_cast<std::size_t>(tv) * c.width + tu;
              const Eigen::Vector3f& mv = tm.vertex[j];
              const Eigen::Vector3f& mn = tm.normal[j];
              if (std::isnan(mn.x())) continue;
              const Eigen::Vector3f p = rf * vs + tf;
              const Eigen::Vector3f diff = p - mv;
              if (diff.squaredNorm() > dmax * dmax) continue;
              if ((rf * ns).dot(mn) < cos_max) continue;
              const float r = mn.dot(diff);
              // Huber weight: flying pixels and the volume's fringe stay in, with less pull.
              const float wt = std::abs(r) <= huber ? 1.0f : huber / std::abs(r);
              Eigen::Matrix<float, 6, 1> j6;
              j6.head<3>() = p.cross(mn);
              j6.tail<3>() = mn;
              hr.selfadjointView<Eigen::Upper>().rankUpdate(j6, wt);
              gr += j6 * (wt * r);
              a.r2 += static_cast<double>(r) * r;
              ++a.count;
            }
            a.h += hr.cast<double>();
            a.g += gr.cast<double>();
          }
        });
        Acc total;
        for (const Acc& a : acc) {
          total.h += a.h;
          total.g += a.g;
          total.r2 += a.r2;
          total.count += a.count;
          total.valid += a.valid;
        }
        Mat6 h = total.h.selfadjointView<Eigen::Upper>();
        res.inliers = total.count;
        res.valid = total.valid;
        res.rms = total.count > 0 ? std::sqrt(total.r2 / total.count) : 0.0;
        if (total.count < 6) break;
        const Vec6 xi = twist_of(pose * prior_center.inverse());
        h += hp;
        const Vec6 g = total.g + hp * xi;
        const Vec6 delta = h.ldlt().solve(-g);
        if (!delta.allFinite()) break;
        pose = exp_twist(delta) * pose;
        if (delta.head<3>().norm() < 1e-6 && delta.tail<3>().norm() < 1e-6) break;
      }
    }
    res.pose = pose;
    return res;
  }

  // 6: integration of the cropped full-resolution depth from pose.
  void integrate(const Eigen::Isometry3d& pose) {
    const Eigen::Isometry3d inv = pose.inverse();
    const double vs = s.voxel_size_m, tr = s.truncation_m;
    const double bsize = kBrick * vs;
    // Bricks the surface band touches.
    brick_list.clear();
    const int stride =
        std::max(1, static_cast<int>(std::floor(bsize / 2 / (s.min_depth_m / full.fx))));
    const int step = std::min(stride, 4);
    for (int v = 0; v < full.height; v += step) {
      for (int u = 0; u < full.width; u += step) {
        const std::uint16_t d = cropped[static_cast<std::size_t>(v) * full.width + u];
        if (d == 0) continue;
        const double z = d * 1e-3;
        const Eigen::Vector3d ray((u - full.cx) / full.fx, (v - full.cy) / full.fy, 1.0);
        for (double dz : {-tr, 0.0, tr}) {
          const Eigen::Vector3d g = (pose * (ray * (z + dz)) - origin) / bsize;
          const int bx = static_cast<int>(std::floor(g.x())),
                    by = static_cast<int>(std::floor(g.y())),
                    bz = static_cast<int>(std::floor(g.z()));
          if (bx < 0 || by < 0 || bz < 0 || bx >= nb || by >= nb || bz >= nb) continue;
          const std::size_t b = (static_cast<std::size_t>(bz) * nb + by) * nb + bx;
          if (!brick_touch[b]) {
            brick_touch[b] = 1;
            brick_list.push_back(static_cast<std::uint32_t>(b));
          }
        }
      }
    }
    std::sort(brick_list.begin(), brick_list.end());
    for (std::uint32_t b : brick_list) {
      brick_touch[b] = 0;
      brick_seen[b] = 1;
    }
    const Eigen::Matrix3d rot = inv.linear();
    const Eigen::Vector3d tra = inv.translation();
    const int maxw = s.max_weight;
    const auto nbricks = static_cast<int>(brick_list.size());
    parallel_chunks(s.run_parallel, s.threads, kChunks, [&](int ch) {
      const int b0 = nbricks * ch / kChunks, b1 = nbricks * (ch + 1) / kChunks;
      for (int bi = b0; bi < b1; ++bi) {
        const std::uint32_t b = brick_list[static_cast<std::size_t>(bi)];
        const int bx = static_cast<int>(b % nb), by = static_cast<int>((b / nb) % nb),
                  bz = static_cast<int>(b / (static_cast<std::uint32_t>(nb) * nb));
        for (int z = bz * kBrick; z < std::min(n, (bz + 1) * kBrick); ++z) {
          for (int y = by * kBrick; y < std::min(n, (by + 1) * kBrick); ++y) {
            const int x0 = bx * kBrick;
            const Eigen::Vector3d p0 = origin + vs * Eigen::Vector3d(x0 + 0.5, y + 0.5, z + 0.5);
            Eigen::Vector3d pc = rot * p0 + tra;
            const Eigen::Vector3d dx = rot.col(0) * vs;
            for (int x = x0; x < std::min(n, x0 + kBrick); ++x, pc += dx) {
              if (pc.z() <= 0) continue;
              const int u = static_cast<int>(std::lround(full.fx * pc.x() / pc.z() + full.cx));
              const int v = static_cast<int>(std::lround(full.fy * pc.y() / pc.z() + full.cy));
              if (u < 0 || v < 0 || u >= full.width || v >= full.height) continue;
              const std::uint16_t dm = cropped[static_cast<std::size_t>(v) * full.width + u];
              if (dm == 0) continue;
              const double sdf = dm * 1e-3 - pc.z();
              if (sdf < -tr) continue;
              const float f = static_cast<float>(std::min(1.0, sdf / tr));
              const std::size_t i = index(x, y, z);
              const int w = weight[i];
              const float old = tsdf[i] * (1.0f / 32767.0f);
              const float nf = (old * static_cast<float>(w) + f) / static_cast<float>(w + 1);
              tsdf[i] = static_cast<std::int16_t>(std::lround(nf * 32767.0f));
              weight[i] = static_cast<std::uint16_t>(std::min(w + 1, maxw));
            }
          }
        }
      }
    });
  }

  // 6b: the frame's colour into the colour volume, over the bricks integrate() touched.
  void integrate_colour(const DepthImage& f, const Eigen::Isometry3d& pose) {
    if (!colour) return;
    recon_parts::DepthView view;
    view.width = full.width;
    view.height = full.height;
    view.fx = full.fx;
    view.fy = full.fy;
    view.cx = full.cx;
    view.cy = full.cy;
    view.depth_mm = cropped;
    view.normal_factor = factor;
    view.normal_width = track.width;
    view.normals = source[0].normal;
    switch (colour->begin_frame(view, f.colour)) {
      case recon_parts::ColourFrameUse::kNoColour:
        ++rep.colour_missing_frames;
        return;
      case recon_parts::ColourFrameUse::kBlurred:
        ++rep.colour_blurred_frames;
        return;
      case recon_parts::ColourFrameUse::kFused:
        ++rep.colour_frames;
        break;
    }
    colour->allocate(brick_list);
    const auto nbricks = static_cast<int>(brick_list.size());
    std::array<recon_parts::GainSums, kChunks> gains{};
    parallel_chunks(s.run_parallel, s.threads, kChunks, [&](int ch) {
      const int b0 = nbricks * ch / kChunks, b1 = nbricks * (ch + 1) / kChunks;
      for (int bi = b0; bi < b1; ++bi) {
        gains[static_cast<std::size_t>(ch)] +=
            colour->measure_brick(brick_list[static_cast<std::size_t>(bi)], pose, s.truncation_m);
      }
    });
    recon_parts::GainSums gain;
    for (const auto& g : gains) gain += g;  // chunk by chunk, in order: any thread count alike
    colour->set_gain(gain);
    parallel_chunks(s.run_parallel, s.threads, kChunks, [&](int ch) {
      const int b0 = nbricks * ch / kChunks, b1 = nbricks * (ch + 1) / kChunks;
      for (int bi = b0; bi < b1; ++bi) {
        colour->integrate_brick(brick_list[static_cast<std::size_t>(bi)], pose, s.truncation_m);
      }
    });
    rep.colour_bricks = colour->used_bricks();
    rep.colour_bricks_dropped = colour->dropped_bricks();
  }

  // Current prior: the configured or estimated axis.
  [[nodiscard]] Mat6 prior() const {
    if (!s.turntable) return Mat6::Zero();
    // The turn prior once the speed is known (three tracked steps).
    return prior_matrix(s, axis_a, axis_c, recent.size() >= 3);
  }

  [[nodiscard]] double predicted_step() const {
    if (recent.empty()) return 0.0;
    double sum = 0.0;
    for (double r : recent) sum += r;
    return sum / static_cast<double>(recent.size());
  }

  // Turn of the relative motion d about the axis (radians, signed).
  [[nodiscard]] double turn_of(const Eigen::Isometry3d& d) const {
    const Eigen::AngleAxisd aa(d.linear());
    return aa.angle() * aa.axis().dot(axis_a);
  }

  void estimate_axis(const Eigen::Isometry3d& pose) {
    const Eigen::AngleAxisd aa(pose.linear());
    Eigen::Vector3d a = aa.axis();
    if (a.dot(axis_a) < 0) a = -a;
    const Eigen::Matrix3d r = pose.linear();
    const Eigen::Vector3d t = pose.translation();
    const Eigen::Matrix3d m = Eigen::Matrix3d::Identity() - r + a * a.transpose();
    Eigen::Vector3d c = m.colPivHouseholderQr().solve(t - a.dot(t) * a);
    c += a.dot(s.axis_point_m - c) * a;  // the point nearest the configured one
    const double angle = deg(std::acos(std::clamp(a.dot(axis_a), -1.0, 1.0)));
    const double dist = (c - s.axis_point_m).norm();
    if (angle <= s.axis_tolerance_deg && dist <= s.axis_tolerance_m && c.allFinite()) {
      // Re-express the turn so far about the new axis.
      turn = turn * a.dot(axis_a);
      axis_a = a;
      axis_c = c;
      rep.axis_estimated = true;
    } else {
      rep.note = "axis estimate rejected (" + std::to_string(angle) + " deg, " +
                 std::to_string(dist) + " m from the configured axis); configured axis used";
    }
    axis_fixed = true;
  }

  FrameResult add(const DepthImage& f) {
    if (f.width <= 0 || f.height <= 0 ||
        f.depth_mm.size() != static_cast<std::size_t>(f.width) * f.height) {
      throw std::invalid_argument("recon: frame " + std::to_string(rep.frames) + ": " +
                                  std::to_string(f.width) + "x" + std::to_string(f.height) +
                                  " with " + std::to_string(f.depth_mm.size()) + " depth values");
    }
    if (!(f.fx > 0 && f.fy > 0)) {
      throw std::invalid_argument("recon: frame " + std::to_string(rep.frames) +
                                  ": intrinsics fx, fy must be > 0");
    }
    if (rep.frames == 0) {
      setup(f);
    } else if (f.width != full.width || f.height != full.height) {
      throw std::invalid_argument("recon: frame " + std::to_string(rep.frames) + " is " +
                                  std::to_string(f.width) + "x" + std::to_string(f.height) +
                                  ", the first was " + std::to_string(full.width) + "x" +
                                  std::to_string(full.height));
    }
    const auto t0 = Clock::now();
    preprocess(f);
    FrameResult out;
    const std::int64_t k = rep.frames;
    if (k == 0) {
      out.tracked = true;
      out.pose = Eigen::Isometry3d::Identity();
      // The keyframe: frame 0's maps in its own (= the reference) frame, every pyramid level.
      for (int l = 0; l < s.pyramid_levels; ++l) {
        keyframe[l].vertex = source[l].vertex;
        keyframe[l].normal = source[l].normal;
      }
    } else {
      const double step = predicted_step();
      const Eigen::Isometry3d pred = rotation_about(axis_a, axis_c, step) * last_good;
      // The first frames go against frame 0 itself, not the volume: a volume of one or two noisy
      // frames at slightly wrong poses biased the turn of every frame tracked against it, and
      // frame-to-model tracking kept that bias for the first hundred degrees (0.35-0.5 degrees
      // behind at 640x480). Against the keyframe each frame's error is its own, and frame 0's pose
      // is exact by definition, so the volume those frames build carries no common bias.
      const bool against_keyframe = std::abs(deg(turn)) < s.keyframe_track_deg;
      const IcpResult r =
          against_keyframe ? icp(source, keyframe, s.pyramid_levels, Eigen::Isometry3d::Identity(),
                                 pred, pred, prior())
                           : icp(source, model, s.pyramid_levels, model_pose, pred, pred, prior());
      out.inliers = r.inliers;
      out.icp_rms_m = r.rms;
      out.tracked = model_valid && r.valid > 0 &&
                    r.inliers >= s.icp_min_inlier_fraction * r.valid && r.rms <= s.icp_max_rms_m;
      out.pose = out.tracked ? r.pose : pred;
    }
    if (out.tracked) {
      if (k > 0) {
        const double inc = turn_of(out.pose * last_good.inverse());
        turn += inc;
        recent.push_back(inc);
        if (recent.size() > 5) recent.erase(recent.begin());
      }
      if (s.turntable && !axis_fixed && std::abs(deg(turn)) >= s.axis_estimation_deg) {
        estimate_axis(out.pose);
      }
      if (s.turntable && s.loop_closure && !rep.loop_closed &&
          std::abs(deg(turn)) >= s.loop_closure_deg) {
        close_loop(out);
      }
      last_good = out.pose;
    } else {
      ++rep.tracking_losses;
    }
    out.turn_deg = deg(turn);
    const auto t1 = Clock::now();
    if (out.tracked) {
      integrate(out.pose);
      integrate_colour(f, out.pose);
      out.integrated = true;
      ++rep.integrated_frames;
      ++rep.tracked_frames;
    }
    const auto t2 = Clock::now();
    // The model for the next frame.
    raycast(last_good, model[0]);
    model_pose = last_good;
    model_valid = true;
    const auto t3 = Clock::now();
    rep.track_seconds += std::chrono::duration<double>((t1 - t0) + (t3 - t2)).count();
    rep.integrate_seconds += std::chrono::duration<double>(t2 - t1).count();
    poses.push_back(out.pose);
    turns.push_back(turn);
    ++rep.frames;
    rep.turn_deg = deg(turn);
    return out;
  }

  void close_loop(FrameResult& out) {
    // Keyframe 0 as a one-level target seen from the identity; rotation about the axis free.
    const Mat6 hp = prior_matrix(s, axis_a, axis_c, false);
    const IcpResult r =
        icp(source, keyframe, 1, Eigen::Isometry3d::Identity(), out.pose, out.pose, hp);
    if (r.valid == 0 || r.inliers < s.icp_min_inlier_fraction * r.valid ||
        r.rms > s.icp_max_rms_m) {
      rep.note += (rep.note.empty() ? "" : "; ") + std::string("loop closure failed to register");
      return;
    }
    const double drift = turn_of(r.pose * out.pose.inverse());
    rep.loop_closed = true;
    rep.loop_drift_deg = deg(drift);
    out.loop_closed = true;
    // Spread the drift over the trajectory in proportion to the turn.
    const double total = turn;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const double share = total != 0.0 ? turns[i] / total : 0.0;
      poses[i] = rotation_about(axis_a, axis_c, drift * share) * poses[i];
    }
    out.pose = r.pose;
    turn += drift;
  }

  // Marching cubes: recon/marching_cubes.cpp.
  [[nodiscard]] TriMesh extract() const {
    return recon_parts::VolumeView{n, nb, origin, s.voxel_size_m, tsdf, weight, brick_seen}
        .extract();
  }
};

Reconstructor::Reconstructor(const ReconSettings& settings)
    : impl_(std::make_unique<Impl>(settings)) {}
Reconstructor::~Reconstructor() = default;

std::size_t Reconstructor::memory_bytes(const ReconSettings& settings, int width, int height) {
  return Impl::memory_bytes_for(settings, width, height);
}

FrameResult Reconstructor::add_frame(const DepthImage& frame) {
  return impl_->add(frame);
}

TriMesh Reconstructor::extract_mesh() const {
  return impl_->extract();
}

VertexColours Reconstructor::extract_colours(const TriMesh& mesh) const {
  return impl_->colour ? impl_->colour->sample(mesh) : VertexColours{};
}

const std::vector<Eigen::Isometry3d>& Reconstructor::poses() const {
  return impl_->poses;
}

ReconReport Reconstructor::report() const {
  ReconReport r = impl_->rep;
  const double secs = r.track_seconds + r.integrate_seconds;
  r.fps = secs > 0 ? static_cast<double>(r.frames) / secs : 0.0;
  r.axis_point_m = impl_->axis_c;
  r.axis_direction = impl_->axis_a;
  return r;
}

TrajectoryError trajectory_error(const std::vector<Eigen::Isometry3d>& estimated,
                                 const std::vector<Eigen::Isometry3d>& truth) {
  TrajectoryError e;
  e.frames = std::min(estimated.size(), truth.size());
  double sum = 0.0;
  for (std::size_t i = 0; i < e.frames; ++i) {
    const double d = (estimated[i].translation() - truth[i].translation()).norm();
    sum += d * d;
    e.max_m = std::max(e.max_m, d);
    const Eigen::AngleAxisd aa(estimated[i].linear() * truth[i].linear().transpose());
    e.max_rot_deg = std::max(e.max_rot_deg, deg(std::abs(aa.angle())));
  }
  e.rms_m = e.frames > 0 ? std::sqrt(sum / static_cast<double>(e.frames)) : 0.0;
  return e;
}

}  // namespace booth::core
