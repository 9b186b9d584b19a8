// SPDX-License-Identifier: Apache-2.0
#pragma once
// KinectFusion-style reconstruction on the CPU in fixed memory: depth frames of a subject turning
// on a turntable in front of a static camera in, one mesh of the subject out.
//
// Frames. The reference frame is the first camera frame (x right, y down, z forward, metres), the
// frame `booth synth --ground-truth` writes its mesh and poses in. A pose is camera k to reference:
// p_ref = pose * p_camera_k; frame 0's pose is the identity. The subject stands still in the
// reference frame; the camera orbits it.
//
// Per frame (add_frame):
//  1. Range crop [min_depth_m, max_depth_m] and subject crop: a vertical cylinder (or box) in the
//     camera frame, so that a static wall and floor never reach the tracker or the volume (they do
//     not turn with the subject and would pin the pose).
//  2. Bilateral filter (spatial Gaussian over a (2r+1)^2 window, range Gaussian in depth) of the
//     cropped depth at the tracking resolution; the tracker sees the filtered depth, the volume the
//     cropped raw depth at full resolution (the TSDF average is the better denoiser, and the
//     filter would round off edges).
//  3. Tracking: projective point-to-plane ICP (Gauss-Newton on the linearised twist, 6x6 normal
//     equations, Eigen LDLT) over a pyramid of `pyramid_levels` (coarse to fine), frame to model:
//     the model is the raycast of the volume from the previous pose, at the tracking resolution.
//     Input wider than tracking_max_width is subsampled (every factor-th pixel) down first (the
//     volume still takes the full depth). The raycast marches the TSDF (trilinear where all 8
//     neighbours are observed), finds the zero crossing between two trilinear samples of opposite
//     sign and interpolates it from those same two values; a stride through unobserved space that
//     lands behind the surface steps back and walks voxel by voxel, so the thin observed band of
//     a young volume is not jumped over. The first frames (turn below keyframe_track_deg) are
//     tracked against frame 0's own filtered maps instead (the keyframe, a pyramid like the
//     source's): a volume of one or two noisy frames gives every frame tracked against it the
//     same turn-angle error, which frame-to-model tracking then keeps; against frame 0, whose pose
//     is exact by definition, each early frame's error is its own.
//  4. Turntable prior (the principled part). The true camera motion is a rotation about one fixed
//     line (the turntable axis) plus a small wobble. Until the turn passes axis_estimation_deg the
//     tracker runs with a prior toward the configured axis (the booth's geometry, axis_point and
//     axis_direction); then the axis is estimated from the tracked pose (the screw axis of the
//     pose at that moment) and used from then on, unless it is further than axis_tolerance from the
//     configured one (then the configured axis is kept and the report says so). Every frame's pose
//     is predicted as the previous pose turned about the axis by the mean recent turn per frame,
//     and ICP minimises
//        sum_i r_i^2  +  sigma_data^2 * xi^T Q xi
//     where xi is the twist from the prediction to the estimate and Q = W - W s s^T W / (s^T W s)
//     with s the twist of a pure rotation about the axis and W = diag(1/sigma_rot^2 x3,
//     1/sigma_trans^2 x3): a Gaussian prior on everything except turning about the axis, so
//     turning is free, the wobble costs little, and the sliding and tilting that let a near
//     body-of-revolution drift cost a lot. The axis is estimated late (90 degrees) because the
//     screw axis of a small turn amplifies pose noise. An optional prior on the turn per frame
//     (prior_sigma_turn_deg, a steady turntable) is off by default: on the synthetic head it made
//     the trajectory worse (docs/findings.md, "Measured in the headers before").
//  5. Loop closure: when the accumulated turn reaches loop_closure_deg (one turn), the frame is
//     registered against frame 0's stored vertex and normal maps (a keyframe of fixed size),
//     with rotation about the axis free; the difference in turn angle is the drift. The drift is
//     spread over the trajectory in proportion to each frame's turn angle (poses() returns the
//     corrected trajectory), and later frames are tracked from the corrected pose. Frames already
//     integrated are not re-integrated (no frame is stored, so memory does not grow with length);
//     the report gives the drift so a caller can see how much the volume carries.
//  6. TSDF integration (projective signed distance along z, truncated to +-truncation_m, running
//     weighted average, weight capped at max_weight) into a dense volume allocated once in the
//     constructor. Only 8^3-voxel bricks that the frame's surface band touches are visited.
//
// Colour (fuse_colour): each integrated frame's colour image, when it has one and it is not
// blurred (its sharpness against the recent frames'), is fused into a sparse colour volume
// beside the TSDF: the bricks the frame touches get colour slots from a pool of
// colour_max_bricks, and each voxel within half the truncation of the frame's surface takes the
// colour where the calibration (depth_to_colour, the colour intrinsics) puts it in the colour
// image (bilinear), if the colour camera sees that point (its own depth, splatted from the
// frame's, within 1 cm) and the view is no more oblique than colour_max_angle_deg: a running
// weighted average (8-bit colour, 8-bit weight) as colour_fusion says. extract_colours
// samples it trilinearly at the vertices.
//
// extract_mesh: marching cubes in its tetrahedral form (every cube cut into six tetrahedra around
// its main diagonal, Kuhn triangulation): no case table, no ambiguous cases, a watertight mesh
// wherever the volume is observed; vertices on the lattice edges are shared (welded), triangles
// face outward (toward positive TSDF). Only cells whose 8 corners all have weight > 0 give faces.
//
// Memory: the volume (4 bytes a voxel: int16 TSDF, uint16 weight) plus a brick mask, the maps of
// one frame at the input and tracking resolutions, and the keyframe pyramid: all sized in the
// constructor from the settings and the first frame's size; no allocation grows with the
// recording's length except poses() (one pose a frame, 128 bytes). memory_bytes() over
// memory_budget_bytes throws MemoryBudgetError in the constructor, before anything is allocated.
//
// Threads: core has no long-lived threads. Inside a call, the per-pixel and per-brick loops run as
// a parallel-for over `threads` threads: the caller's plus threads - 1 from the caller's runner
// (ReconSettings::run_parallel: boothd keeps its workers for the process's life), else started
// and joined before the call returns. The work is cut into a fixed number of chunks independent of
// `threads`, and reductions are summed chunk by chunk in order, so results are bit-identical for
// any thread count.
//
// Errors: a frame of another size than the first, or with non-positive intrinsics, throws
// std::invalid_argument. Tracking failure is an expected outcome (FrameResult::tracked = false):
// the frame is not integrated and the next one is predicted from the last good pose.

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "booth/core/colour.hpp"
#include "booth/core/mesh.hpp"

namespace booth::core {

// The colour image taken with a depth image: width x height RGB888 (R, G, B bytes a pixel,
// row-major from the top-left; rgb empty: the frame has no colour), the colour camera's pinhole
// intrinsics (the convention of the depth image below), and where it sits:
// p_colour = depth_to_colour * p_depth (metres).
struct ColourImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  Eigen::Isometry3d depth_to_colour = Eigen::Isometry3d::Identity();
};

// One depth image, core's own (firmware copies device::DepthFrame into it). depth_mm is width *
// height values, row-major from the top-left, millimetres, 0 = no measurement. Pixel (u, v) with
// depth z back-projects to ((u - cx) z / fx, (v - cy) z / fy, z).
struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint16_t> depth_mm;
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  std::int64_t timestamp_us = 0;
  ColourImage colour;  // fused when ReconSettings::fuse_colour (below)
};

enum class ColourFusion {
  // Each view weighted by its angle to the surface (full to 60 degrees, falling to 0 at 90), and
  // each frame's exposure and white balance matched to the volume's (its per-channel gain against
  // the voxels already settled), the scan's mean gain restored at the end.
  kWeighted,
  kPlain,  // every view alike, no exposure or white-balance correction: plain per-voxel averaging
};

enum class CropShape {
  kCylinder,  // axis along the camera's y through crop_center_m, radius crop_radius_m
  kBox,       // |x - cx|, |z - cz| <= crop_radius_m
};

struct ReconSettings {
  // Depth filtering.
  double min_depth_m = 0.4;
  double max_depth_m = 1.5;
  int bilateral_radius_px = 2;      // window (2r+1)^2 at the tracking resolution; 0 = no filter
  double bilateral_sigma_px = 1.5;  // spatial sigma, pixels
  double bilateral_sigma_depth_m = 0.01;  // range sigma

  // Subject crop, in the camera frame (static: the camera does not move). Both shapes also keep
  // |y - crop_center_m.y| <= crop_half_height_m.
  CropShape crop_shape = CropShape::kCylinder;
  Eigen::Vector3d crop_center_m{0.0, 0.0, 0.7};
  double crop_radius_m = 0.18;
  double crop_half_height_m = 0.16;

  // The volume: resolution^3 voxels of voxel_size_m, centred on volume_center_m (reference frame).
  int volume_resolution = 240;
  double voxel_size_m = 0.00125;
  Eigen::Vector3d volume_center_m{0.0, 0.0, 0.7};
  double truncation_m = 0.005;
  int max_weight = 128;
  std::size_t memory_budget_bytes = std::size_t{64} << 20;

  // Tracking.
  int pyramid_levels = 3;
  int iterations[4] = {8, 6, 4, 4};  // per level, finest first
  int tracking_max_width = 320;
  double icp_max_distance_m = 0.02;  // at the finest level; doubled per coarser level
  double icp_max_normal_deg = 30.0;
  double icp_min_inlier_fraction = 0.25;  // of the valid source pixels, else tracking fails
  double icp_max_rms_m = 0.006;           // finest-level point-to-plane RMS, else tracking fails

  // Turntable prior (see above). axis_direction need not be unit; its sign does not matter.
  bool turntable = true;
  Eigen::Vector3d axis_point_m{0.0, 0.0, 0.7};
  Eigen::Vector3d axis_direction{0.0, -1.0, 0.0};
  double axis_estimation_deg = 90.0;
  double axis_tolerance_deg = 10.0;    // direction
  double axis_tolerance_m = 0.05;      // position
  double prior_sigma_data_m = 0.0015;  // the depth noise the prior is weighed against
  // Per frame, off-axis rotation and translation off the axis motion. Until the axis is
  // estimated the prior pulls toward the configured axis, and the estimate, taken from the tracked
  // poses, inherits that pull: with 0.05 degrees and 0.3 mm it came out 0.2 degrees off the true
  // axis, which cost 4-5 mm along the axis at half a turn; twice that lets the data move the poses
  // (0.08 degrees off; 4 times was worse again at 320x240).
  double prior_sigma_rot_deg = 0.1;
  double prior_sigma_trans_m = 0.0006;
  // The turn per frame's deviation from the mean of the last five (a turntable turns steadily);
  // 0 leaves the turn free.
  double prior_sigma_turn_deg = 0.0;
  bool loop_closure = true;
  double loop_closure_deg = 330.0;
  // Frames whose turn so far (before the frame) is below this are tracked against frame 0's
  // filtered maps (the keyframe) instead of the raycast of the volume; 0 = always the volume.
  double keyframe_track_deg = 15.0;

  int threads = 2;  // >= 1
  // Runs job(t) for every t in [0, n), t = 0 on the calling thread, and returns when all have
  // finished. Empty: each loop starts n - 1 std::threads and joins them. A scan runs some ten
  // thousand loops; boothd passes long-lived workers (firmware/src/daemon/workers.hpp), because a
  // thread start per loop cost little natively but, under qemu-user, left the emulator's memory
  // growing with every few starts (docs/findings.md, "Measured in the headers before").
  using ParallelRunner = std::function<void(int n, const std::function<void(int)>& job)>;
  ParallelRunner run_parallel = {};

  // Colour (see "Colour" above). Off: frames' colour images are ignored and nothing is allocated
  // for them; on, the colour volume counts in memory_bytes and the budget.
  bool fuse_colour = false;
  int colour_max_bricks = 0;  // coloured bricks (2 KiB each); 0 = a quarter of the volume's bricks
  ColourFusion colour_fusion = ColourFusion::kWeighted;
  double colour_max_angle_deg = 75.0;  // views more oblique to the surface are not used
  // A frame whose sharpness (mean |Laplacian| of its grey image over the subject) is below this
  // fraction of the median of the last 15 frames' is left out as blurred; 0 = none left out.
  double colour_blur_ratio = 0.6;
};

struct FrameResult {
  bool tracked = false;     // false: ICP did not converge to a credible pose; not integrated
  bool integrated = false;  // fused into the volume
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // camera to reference
  double turn_deg = 0.0;     // accumulated turn about the axis since frame 0
  int inliers = 0;           // finest-level ICP correspondences
  double icp_rms_m = 0.0;    // finest-level point-to-plane RMS
  bool loop_closed = false;  // this frame closed the loop
};

struct ReconReport {
  std::int64_t frames = 0;
  std::int64_t tracked_frames = 0;
  std::int64_t tracking_losses = 0;  // frames with tracked = false
  std::int64_t integrated_frames = 0;
  double track_seconds = 0.0;  // filtering + tracking + raycast, wall clock
  double integrate_seconds = 0.0;
  double fps = 0.0;              // frames / (track_seconds + integrate_seconds)
  std::size_t volume_bytes = 0;  // the TSDF voxels
  std::size_t memory_bytes = 0;  // everything allocated in the constructor and first frame
  int volume_resolution = 0;
  double voxel_size_m = 0.0;
  bool axis_estimated = false;  // false: the configured axis was used
  Eigen::Vector3d axis_point_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_direction = Eigen::Vector3d::Zero();
  double turn_deg = 0.0;  // accumulated at the last frame
  bool loop_closed = false;
  double loop_drift_deg = 0.0;  // turn-angle drift found at loop closure
  std::string note;             // why the axis estimate was rejected, etc.
  // Colour (fuse_colour): frames whose colour was fused, integrated frames that came without
  // colour, and those left out as blurred; the colour volume's bricks in use, those the pool
  // had no room for, and its bytes.
  std::int64_t colour_frames = 0;
  std::int64_t colour_missing_frames = 0;
  std::int64_t colour_blurred_frames = 0;
  int colour_bricks = 0;
  std::int64_t colour_bricks_dropped = 0;
  std::size_t colour_bytes = 0;
};

class Reconstructor {
 public:
  // Checks the settings (std::invalid_argument naming the field and value) and the memory budget
  // (MemoryBudgetError from simplify.hpp with the bytes needed), then allocates the volume.
  explicit Reconstructor(const ReconSettings& settings);
  ~Reconstructor();
  Reconstructor(const Reconstructor&) = delete;
  Reconstructor& operator=(const Reconstructor&) = delete;

  // Bytes the settings need for frames of width x height (the volume plus per-frame maps).
  [[nodiscard]] static std::size_t memory_bytes(const ReconSettings& settings, int width,
                                                int height);

  // Tracks and integrates one frame. The first frame defines the reference frame and the image
  // size. O(pixels + touched bricks * 512) per frame.
  FrameResult add_frame(const DepthImage& frame);

  // The surface (TSDF zero level) as a mesh in the reference frame, metres. O(voxels).
  [[nodiscard]] TriMesh extract_mesh() const;

  // The fused colour at each vertex of `mesh` (extract_mesh's, or any mesh in the reference
  // frame): empty when no colour was fused. O(V).
  [[nodiscard]] VertexColours extract_colours(const TriMesh& mesh) const;

  // Poses of every frame so far (camera to reference), loop-closure corrected.
  [[nodiscard]] const std::vector<Eigen::Isometry3d>& poses() const;

  [[nodiscard]] ReconReport report() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Trajectory error of estimated against true camera poses (both camera to reference), over the
// frames both hold: camera-centre distance, RMS and max in metres, and the rotation error's max in
// degrees.
struct TrajectoryError {
  std::size_t frames = 0;
  double rms_m = 0.0;
  double max_m = 0.0;
  double max_rot_deg = 0.0;
};
[[nodiscard]] TrajectoryError trajectory_error(const std::vector<Eigen::Isometry3d>& estimated,
                                               const std::vector<Eigen::Isometry3d>& truth);

}  // namespace booth::core
