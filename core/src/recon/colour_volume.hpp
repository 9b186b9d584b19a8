// SPDX-License-Identifier: Apache-2.0
#pragma once
// The reconstruction's colour (recon.hpp, "Colour"; private to core/src/recon/): a sparse volume
// of per-voxel colour beside the TSDF, in bricks of 8^3 voxels taken from a pool of fixed size,
// integrated from each frame's colour image through the depth-to-colour calibration, and sampled
// at the vertices of the extracted mesh.

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "booth/core/colour.hpp"
#include "booth/core/recon.hpp"

namespace booth::core::recon_parts {

// The depth camera of one frame as the colour integration needs it: pinhole intrinsics, the
// cropped depth (mm, 0 = none) at full resolution, and unit normals at a resolution `factor`
// times coarser (x = NaN: none), both in the depth camera's frame.
struct DepthView {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::span<const std::uint16_t> depth_mm;
  int normal_factor = 1;
  int normal_width = 0;
  std::span<const Eigen::Vector3f> normals;
};

// A frame's colours against the volume's, summed over the voxels both have (settled ones):
// their ratio is the frame's exposure and white balance relative to the volume's.
struct GainSums {
  Eigen::Vector3d model = Eigen::Vector3d::Zero();
  Eigen::Vector3d seen = Eigen::Vector3d::Zero();
  std::size_t voxels = 0;
  GainSums& operator+=(const GainSums& o) {
    model += o.model;
    seen += o.seen;
    voxels += o.voxels;
    return *this;
  }
};

// What one frame's colour came to (ReconReport's colour counts).
enum class ColourFrameUse { kFused, kNoColour, kBlurred };

class ColourVolume {
 public:
  // n^3 voxels of side voxel_size_m from origin (as the TSDF), nb^3 bricks, at most max_bricks of
  // them coloured. Allocates the pool (bytes(max_bricks)) and the brick table.
  ColourVolume(int n, int nb, const Eigen::Vector3d& origin, double voxel_size_m, int max_bricks,
               const ReconSettings& settings);

  // Bytes of a volume of nb^3 bricks with max_bricks coloured (pool + brick table).
  [[nodiscard]] static std::size_t bytes(int nb, int max_bricks);

  // Readies one frame: checks its colour image (none, or blurred against the last frames'
  // sharpness: the frame is then not used), and splats its depth into the colour camera (the
  // colour camera's own depth, for occlusion). Returns what the frame will be used for.
  ColourFrameUse begin_frame(const DepthView& depth, const ColourImage& colour);

  // Gives bricks colour slots, in order (call once per frame, before integrate_brick, from one
  // thread). Bricks beyond the pool get none (counted in dropped_bricks()).
  void allocate(std::span<const std::uint32_t> bricks);

  // Exposure and white balance: the frame's colours against the settled voxels of brick b
  // (thread-safe; sum the bricks' in a fixed order), then set_gain with the whole frame's sums
  // (the camera's drift undone: the frame's colours are scaled per channel to the volume's).
  [[nodiscard]] GainSums measure_brick(std::uint32_t b, const Eigen::Isometry3d& pose,
                                       double truncation_m) const;
  void set_gain(const GainSums& sums);

  // Fuses the frame begun last into brick b (camera to reference `pose`), its colours scaled by
  // the gain set. Thread-safe across different bricks.
  void integrate_brick(std::uint32_t b, const Eigen::Isometry3d& pose, double truncation_m);

  // Each vertex's colour (reference frame), trilinear over the coloured voxels around it;
  // vertices with none take their neighbours' (spread over the faces), grey when nothing
  // reaches them. Empty when nothing was fused.
  [[nodiscard]] VertexColours sample(const TriMesh& mesh) const;

  [[nodiscard]] int used_bricks() const { return used_; }
  [[nodiscard]] std::int64_t dropped_bricks() const { return dropped_; }
  [[nodiscard]] std::int64_t fused_frames() const { return fused_frames_; }

 private:
  struct Voxel {
    std::uint8_t r = 0, g = 0, b = 0, w = 0;
  };
  [[nodiscard]] double sharpness(const ColourImage& colour) const;
  void splat_depth(const DepthView& depth, const ColourImage& colour);
  [[nodiscard]] bool sample_at(const Eigen::Vector3d& p, Eigen::Vector3d& rgb) const;
  // Calls visit(pool index, colour seen, view weight) for each voxel of brick b near the frame's
  // surface that the colour camera sees.
  template <class Visit>
  void for_each_seen_voxel(std::uint32_t b, const Eigen::Isometry3d& pose, double truncation_m,
                           const Visit& visit) const;
  [[nodiscard]] int view_weight(double cos_view) const;

  int n_, nb_;
  Eigen::Vector3d origin_;
  double voxel_size_m_;
  int max_bricks_;
  bool plain_;            // plain averaging (ColourFusion::kPlain)
  double cos_max_angle_;  // views more oblique than colour_max_angle_deg are not used
  double blur_ratio_;
  std::vector<std::int32_t> slot_;  // brick -> pool slot, -1 = none
  std::vector<Voxel> pool_;         // max_bricks * 512
  int used_ = 0;
  std::int64_t dropped_ = 0;
  std::int64_t fused_frames_ = 0;
  std::vector<double> recent_sharpness_;  // the last frames', for the blur test

  // The frame being integrated.
  DepthView depth_;
  const ColourImage* colour_ = nullptr;
  Eigen::Vector3d gain_ = Eigen::Vector3d::Ones();
  Eigen::Vector3d gain_sum_ = Eigen::Vector3d::Zero();  // over the frames fused
  Eigen::Isometry3d depth_to_colour_ = Eigen::Isometry3d::Identity();
  std::vector<float> colour_z_;  // the colour camera's depth (m), +inf where none
};

}  // namespace booth::core::recon_parts
