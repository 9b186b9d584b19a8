// SPDX-License-Identifier: Apache-2.0
// The reconstruction's colour volume (colour_volume.hpp): per frame, the blur test and the colour
// camera's own depth; per brick, the weighted running average of each surface voxel's colour;
// at the end, the colour at each vertex.

#include "colour_volume.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "volume.hpp"

namespace booth::core::recon_parts {
namespace {

constexpr int kBrickVoxels = kBrick * kBrick * kBrick;
constexpr std::size_t kSharpnessHistory = 15;
constexpr double kOcclusionM = 0.01;  // the colour camera's depth and the voxel's agree
constexpr int kWeightScale = 16;      // a full view adds 16 to a voxel's weight
constexpr float kInf = std::numeric_limits<float>::infinity();
// Exposure and white balance: a voxel of this weight or more (4 full views) is settled enough to
// measure a frame's gain against, a gain needs this many of them, and stays within this factor.
constexpr int kSettledWeight = 4 * kWeightScale;
constexpr std::size_t kMinGainVoxels = 500;
constexpr double kMaxGain = 1.25;

std::size_t at(int x, int y, int width) {
  return static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
         static_cast<std::size_t>(x);
}

double grey(const ColourImage& c, int x, int y) {
  const std::uint8_t* p = &c.rgb[3 * at(x, y, c.width)];
  return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
}

// The colour at continuous pixel (x, y) (pixel centres at integers), bilinear; false outside.
bool bilinear(const ColourImage& c, double x, double y, Eigen::Vector3d& out) {
  if (!(x >= 0.0 && y >= 0.0 && x <= c.width - 1.0 && y <= c.height - 1.0)) {
    return false;
  }
  const int x0 = std::min(static_cast<int>(x), c.width - 2);
  const int y0 = std::min(static_cast<int>(y), c.height - 2);
  const double fx = x - x0;
  const double fy = y - y0;
  out.setZero();
  for (int dy = 0; dy < 2; ++dy) {
    for (int dx = 0; dx < 2; ++dx) {
      const double w = (dx != 0 ? fx : 1.0 - fx) * (dy != 0 ? fy : 1.0 - fy);
      const std::uint8_t* p = &c.rgb[3 * at(x0 + dx, y0 + dy, c.width)];
      out += w * Eigen::Vector3d(p[0], p[1], p[2]);
    }
  }
  return true;
}

std::uint8_t to_byte(double v) {
  return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
}

}  // namespace

ColourVolume::ColourVolume(int n, int nb, const Eigen::Vector3d& origin, double voxel_size_m,
                           int max_bricks, const ReconSettings& settings)
    : n_(n),
      nb_(nb),
      origin_(origin),
      voxel_size_m_(voxel_size_m),
      max_bricks_(max_bricks),
      plain_(settings.colour_fusion == ColourFusion::kPlain),
      cos_max_angle_(std::cos(settings.colour_max_angle_deg * std::numbers::pi / 180.0)),
      blur_ratio_(settings.colour_blur_ratio) {
  slot_.assign(static_cast<std::size_t>(nb) * nb * nb, -1);
  pool_.assign(static_cast<std::size_t>(max_bricks) * kBrickVoxels, Voxel{});
  recent_sharpness_.reserve(kSharpnessHistory);
}

std::size_t ColourVolume::bytes(int nb, int max_bricks) {
  return static_cast<std::size_t>(nb) * nb * nb * sizeof(std::int32_t) +
         static_cast<std::size_t>(max_bricks) * kBrickVoxels * sizeof(Voxel);
}

// Mean |Laplacian| of the grey image over the pixels the colour camera sees the subject at.
double ColourVolume::sharpness(const ColourImage& c) const {
  double sum = 0.0;
  std::size_t count = 0;
  for (int y = 1; y + 1 < c.height; ++y) {
    for (int x = 1; x + 1 < c.width; ++x) {
      if (colour_z_[at(x, y, c.width)] == kInf) continue;
      const double lap = 4.0 * grey(c, x, y) - grey(c, x - 1, y) - grey(c, x + 1, y) -
                         grey(c, x, y - 1) - grey(c, x, y + 1);
      sum += std::abs(lap);
      ++count;
    }
  }
  return count > 0 ? sum / static_cast<double>(count) : 0.0;
}

// The frame's depth points, carried into the colour camera: each keeps the nearest at its pixel
// and the 8 around it (the two cameras' pixels are about the same size; a point's splat of 3x3
// closes the gaps between neighbours).
void ColourVolume::splat_depth(const DepthView& d, const ColourImage& c) {
  colour_z_.assign(static_cast<std::size_t>(c.width) * static_cast<std::size_t>(c.height), kInf);
  const Eigen::Matrix3d r = depth_to_colour_.linear();
  const Eigen::Vector3d t = depth_to_colour_.translation();
  for (int v = 0; v < d.height; ++v) {
    for (int u = 0; u < d.width; ++u) {
      const std::uint16_t mm = d.depth_mm[at(u, v, d.width)];
      if (mm == 0) continue;
      const double z = mm * 1e-3;
      const Eigen::Vector3d p((u - d.cx) * z / d.fx, (v - d.cy) * z / d.fy, z);
      const Eigen::Vector3d q = r * p + t;
      if (q.z() <= 0.0) continue;
      const auto x = static_cast<int>(std::lround(c.fx * q.x() / q.z() + c.cx));
      const auto y = static_cast<int>(std::lround(c.fy * q.y() / q.z() + c.cy));
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (x + dx < 0 || y + dy < 0 || x + dx >= c.width || y + dy >= c.height) continue;
          float& cz = colour_z_[at(x + dx, y + dy, c.width)];
          cz = std::min(cz, static_cast<float>(q.z()));
        }
      }
    }
  }
}

ColourFrameUse ColourVolume::begin_frame(const DepthView& depth, const ColourImage& colour) {
  colour_ = nullptr;
  if (colour.rgb.empty() || colour.width < 3 || colour.height < 3 ||
      colour.rgb.size() != static_cast<std::size_t>(colour.width) * colour.height * 3 ||
      !(colour.fx > 0.0 && colour.fy > 0.0)) {
    return ColourFrameUse::kNoColour;
  }
  depth_ = depth;
  depth_to_colour_ = colour.depth_to_colour;
  splat_depth(depth, colour);
  const double s = sharpness(colour);
  std::vector<double> sorted = recent_sharpness_;
  if (recent_sharpness_.size() == kSharpnessHistory) {
    recent_sharpness_.erase(recent_sharpness_.begin());
  }
  recent_sharpness_.push_back(s);
  if (blur_ratio_ > 0.0 && sorted.size() >= 5) {
    std::nth_element(sorted.begin(),
                     sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    if (s < blur_ratio_ * sorted[sorted.size() / 2]) {
      return ColourFrameUse::kBlurred;
    }
  }
  colour_ = &colour;
  gain_ = Eigen::Vector3d::Ones();
  ++fused_frames_;
  return ColourFrameUse::kFused;
}

void ColourVolume::allocate(std::span<const std::uint32_t> bricks) {
  if (colour_ == nullptr) return;
  for (const std::uint32_t b : bricks) {
    if (slot_[b] >= 0) continue;
    if (used_ == max_bricks_) {
      ++dropped_;
      continue;
    }
    slot_[b] = used_++;
  }
}

template <class Visit>
void ColourVolume::for_each_seen_voxel(std::uint32_t b, const Eigen::Isometry3d& pose,
                                       double truncation_m, const Visit& visit) const {
  const ColourImage& c = *colour_;
  const DepthView& d = depth_;
  const std::size_t first = static_cast<std::size_t>(slot_[b]) * kBrickVoxels;
  const auto ub = static_cast<std::uint32_t>(nb_);
  const int bx = static_cast<int>(b % ub), by = static_cast<int>((b / ub) % ub),
            bz = static_cast<int>(b / (ub * ub));
  const Eigen::Isometry3d to_camera = pose.inverse();
  const double band = 0.5 * truncation_m;
  for (int i = 0; i < kBrickVoxels; ++i) {
    const int x = bx * kBrick + i % kBrick, y = by * kBrick + (i / kBrick) % kBrick,
              z = bz * kBrick + i / (kBrick * kBrick);
    if (x >= n_ || y >= n_ || z >= n_) continue;
    const Eigen::Vector3d pc =
        to_camera * (origin_ + voxel_size_m_ * Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5));
    if (pc.z() <= 0.0) continue;
    const auto u = static_cast<int>(std::lround(d.fx * pc.x() / pc.z() + d.cx));
    const auto v = static_cast<int>(std::lround(d.fy * pc.y() / pc.z() + d.cy));
    if (u < 0 || v < 0 || u >= d.width || v >= d.height) continue;
    const std::uint16_t mm = d.depth_mm[at(u, v, d.width)];
    if (mm == 0 || std::abs(mm * 1e-3 - pc.z()) > band) continue;
    const int nu = std::min(u / d.normal_factor, d.normal_width - 1);
    const int nv = v / d.normal_factor;
    const Eigen::Vector3f& nrm = d.normals[at(nu, nv, d.normal_width)];
    if (std::isnan(nrm.x())) continue;
    const double cos_view = std::abs(nrm.cast<double>().dot(pc.normalized()));
    if (cos_view < cos_max_angle_) continue;
    const Eigen::Vector3d q = depth_to_colour_ * pc;
    if (q.z() <= 0.0) continue;
    const double cx = c.fx * q.x() / q.z() + c.cx;
    const double cy = c.fy * q.y() / q.z() + c.cy;
    const auto px = static_cast<int>(std::lround(cx));
    const auto py = static_cast<int>(std::lround(cy));
    if (px < 0 || py < 0 || px >= c.width || py >= c.height) continue;
    if (q.z() - colour_z_[at(px, py, c.width)] > kOcclusionM) continue;  // hidden from it
    Eigen::Vector3d rgb;
    if (!bilinear(c, cx, cy, rgb)) continue;
    visit(first + static_cast<std::size_t>(i), rgb, view_weight(cos_view));
  }
}

int ColourVolume::view_weight(double cos_view) const {
  if (plain_) return kWeightScale;
  // Full weight down to 60 degrees from the surface normal, then falling to 0 at 90: the views
  // that foreshorten a pixel over much of the surface, and that a small pose error moves most.
  // (Weighting by cos^2 and by distance as well did worse on the painted head: a median dE76 of
  // 2.2 against 2.0 for this, docs/findings.md.)
  const double w = cos_view >= 0.5 ? 1.0 : 2.0 * cos_view;
  return std::clamp(static_cast<int>(std::lround(kWeightScale * w)), 1, 255);
}

GainSums ColourVolume::measure_brick(std::uint32_t b, const Eigen::Isometry3d& pose,
                                     double truncation_m) const {
  GainSums sums;
  if (colour_ == nullptr || slot_[b] < 0) return sums;
  for_each_seen_voxel(b, pose, truncation_m, [&](std::size_t i, const Eigen::Vector3d& rgb, int) {
    const Voxel& vx = pool_[i];
    if (vx.w < kSettledWeight) return;
    sums.model += Eigen::Vector3d(vx.r, vx.g, vx.b);
    sums.seen += rgb;
    ++sums.voxels;
  });
  return sums;
}

void ColourVolume::set_gain(const GainSums& sums) {
  gain_ = Eigen::Vector3d::Ones();
  if (!plain_ && sums.voxels >= kMinGainVoxels) {
    for (int ch = 0; ch < 3; ++ch) {
      if (sums.seen[ch] > 0.0) {
        gain_[ch] = std::clamp(sums.model[ch] / sums.seen[ch], 1.0 / kMaxGain, kMaxGain);
      }
    }
  }
  gain_sum_ += gain_;
}

void ColourVolume::integrate_brick(std::uint32_t b, const Eigen::Isometry3d& pose,
                                   double truncation_m) {
  if (colour_ == nullptr || slot_[b] < 0) return;
  for_each_seen_voxel(b, pose, truncation_m,
                      [&](std::size_t i, const Eigen::Vector3d& seen, int w_new) {
                        const Eigen::Vector3d rgb = seen.cwiseProduct(gain_);
                        Voxel& vx = pool_[i];
                        const int w_old = vx.w;
                        const double total = w_old + w_new;
                        vx.r = to_byte((vx.r * w_old + rgb.x() * w_new) / total);
                        vx.g = to_byte((vx.g * w_old + rgb.y() * w_new) / total);
                        vx.b = to_byte((vx.b * w_old + rgb.z() * w_new) / total);
                        vx.w = static_cast<std::uint8_t>(std::min(255, w_old + w_new));
                      });
}

// Trilinear over the coloured voxels among the 8 around p; false when none is coloured.
bool ColourVolume::sample_at(const Eigen::Vector3d& p, Eigen::Vector3d& rgb) const {
  const Eigen::Vector3d g = (p - origin_) / voxel_size_m_ - Eigen::Vector3d::Constant(0.5);
  const int x0 = static_cast<int>(std::floor(g.x()));
  const int y0 = static_cast<int>(std::floor(g.y()));
  const int z0 = static_cast<int>(std::floor(g.z()));
  const Eigen::Vector3d f = g - Eigen::Vector3d(x0, y0, z0);
  rgb.setZero();
  double total = 0.0;
  for (int corner = 0; corner < 8; ++corner) {
    const int dx = corner & 1, dy = (corner >> 1) & 1, dz = corner >> 2;
    const int x = x0 + dx, y = y0 + dy, z = z0 + dz;
    if (x < 0 || y < 0 || z < 0 || x >= n_ || y >= n_ || z >= n_) continue;
    const std::size_t b =
        (static_cast<std::size_t>(z / kBrick) * nb_ + y / kBrick) * nb_ + x / kBrick;
    if (slot_[b] < 0) continue;
    const Voxel& vx =
        pool_[static_cast<std::size_t>(slot_[b]) * kBrickVoxels +
              static_cast<std::size_t>(((z % kBrick) * kBrick + y % kBrick) * kBrick + x % kBrick)];
    if (vx.w == 0) continue;
    const double w = (dx != 0 ? f.x() : 1.0 - f.x()) * (dy != 0 ? f.y() : 1.0 - f.y()) *
                     (dz != 0 ? f.z() : 1.0 - f.z());
    rgb += w * Eigen::Vector3d(vx.r, vx.g, vx.b);
    total += w;
  }
  if (total <= 1e-9) return false;
  rgb /= total;
  return true;
}

VertexColours ColourVolume::sample(const TriMesh& mesh) const {
  if (fused_frames_ == 0) return {};
  const std::size_t nv = mesh.positions.size();
  std::vector<Eigen::Vector3d> rgb(nv, Eigen::Vector3d::Zero());
  std::vector<std::uint8_t> known(nv, 0);
  for (std::size_t i = 0; i < nv; ++i) {
    known[i] = sample_at(mesh.positions[i].cast<double>(), rgb[i]) ? 1 : 0;
  }
  // Vertices without a coloured voxel near them take the mean of their coloured neighbours,
  // ring by ring (a few passes cover the small gaps the colour camera did not see).
  for (int pass = 0; pass < 32; ++pass) {
    std::vector<Eigen::Vector3d> sum(nv, Eigen::Vector3d::Zero());
    std::vector<int> count(nv, 0);
    for (const Face& f : mesh.faces) {
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t a = f[k];
        for (int j = 1; j < 3; ++j) {
          const std::uint32_t o = f[(k + j) % 3];
          if (known[a] == 0 && known[o] != 0) {
            sum[a] += rgb[o];
            ++count[a];
          }
        }
      }
    }
    bool changed = false;
    for (std::size_t i = 0; i < nv; ++i) {
      if (known[i] == 0 && count[i] > 0) {
        rgb[i] = sum[i] / count[i];
        known[i] = 1;
        changed = true;
      }
    }
    if (!changed) break;
  }
  // The volume holds colour as the first frames' exposure and white balance saw it; the camera's
  // mean over the scan is the better reference (its drift goes both ways): undo the mean gain.
  const Eigen::Vector3d mean_gain = gain_sum_ / static_cast<double>(fused_frames_);
  VertexColours out(nv, Rgb8{128, 128, 128});
  for (std::size_t i = 0; i < nv; ++i) {
    if (known[i] == 0) continue;
    const Eigen::Vector3d c = rgb[i].cwiseQuotient(mean_gain);
    out[i] = {to_byte(c.x()), to_byte(c.y()), to_byte(c.z())};
  }
  return out;
}

}  // namespace booth::core::recon_parts
