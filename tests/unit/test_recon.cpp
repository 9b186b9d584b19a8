// SPDX-License-Identifier: Apache-2.0
// The reconstruction (core/recon.hpp): TSDF fusion and marching cubes of analytic depth images
// with known answers, ICP on a scene of spheres with known motion, the memory budget, determinism
// across thread counts, and one whole turn of the bundled head through the virtual Kinect against
// its ground truth.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "booth/core/mesh_io.hpp"
#include "booth/core/recon.hpp"
#include "booth/core/simplify.hpp"
#include "booth/core/surface_distance.hpp"
#include "booth/device/depth_source.hpp"
#include "booth/device/virtual_kinect.hpp"
#include "test_support.hpp"

namespace booth::core {
namespace {

namespace fs = std::filesystem;

struct Sphere {
  Eigen::Vector3d centre;
  double radius;
};

// A 320x240 depth image (fx = fy = 262.5, the virtual Kinect's) of spheres given in the reference
// frame, seen by a camera at `pose` (camera to reference), depth rounded to whole millimetres.
DepthImage render(const std::vector<Sphere>& scene, const Eigen::Isometry3d& pose) {
  DepthImage img;
  img.width = 320;
  img.height = 240;
  img.fx = img.fy = 262.5;
  img.cx = 160;
  img.cy = 120;
  img.depth_mm.assign(320 * 240, 0);
  const Eigen::Vector3d o = pose.translation();
  for (int v = 0; v < 240; ++v) {
    for (int u = 0; u < 320; ++u) {
      const Eigen::Vector3d dc((u - img.cx) / img.fx, (v - img.cy) / img.fy, 1.0);
      const Eigen::Vector3d d = pose.linear() * dc;  // z component 1 in camera: t is the depth
      double best = 1e9;
      for (const Sphere& s : scene) {
        const Eigen::Vector3d oc = o - s.centre;
        const double a = d.squaredNorm(), b = 2 * oc.dot(d),
                     c = oc.squaredNorm() - s.radius * s.radius;
        const double disc = b * b - 4 * a * c;
        if (disc < 0) continue;
        const double t = (-b - std::sqrt(disc)) / (2 * a);
        if (t > 0) best = std::min(best, t);
      }
      if (best < 1e8)
        img.depth_mm[static_cast<std::size_t>(v) * 320 + u] =
            static_cast<std::uint16_t>(std::lround(best * 1000));
    }
  }
  return img;
}

// Camera k of a turntable: the camera orbits the vertical axis through (0, 0, 0.7) by `deg`.
Eigen::Isometry3d orbit(double deg) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() =
      Eigen::AngleAxisd(deg * std::numbers::pi / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d c(0, 0, 0.7);
  t.translation() = c - t.linear() * c;
  return t;
}

// A lumpy, asymmetric scene: a head-sized ball with three smaller ones stuck to its front.
std::vector<Sphere> lumpy() {
  return {{{0, 0, 0.7}, 0.08},
          {{0.05, -0.04, 0.64}, 0.03},
          {{-0.045, 0.035, 0.645}, 0.025},
          {{0.0, 0.065, 0.66}, 0.02}};
}

ReconSettings small_settings() {
  ReconSettings s;
  s.volume_resolution = 160;  // 0.2 m at 1.25 mm
  return s;
}

TEST(Recon, SphereFromFixedPosesHasItsRadiusWithinAVoxel) {
  // Ten frames of a 0.1 m ball seen from a still camera: the extracted front cap must lie on the
  // sphere. Marching cubes interpolates the zero crossing, so the vertices' distance from the
  // centre must be the radius within one voxel (1.25 mm), and on average within a quarter voxel.
  const std::vector<Sphere> scene = {{{0, 0, 0.7}, 0.1}};
  ReconSettings s = small_settings();
  s.volume_resolution = 200;
  Reconstructor r(s);
  for (int k = 0; k < 10; ++k) {
    const FrameResult f = r.add_frame(render(scene, Eigen::Isometry3d::Identity()));
    EXPECT_TRUE(f.tracked) << "frame " << k;
  }
  const TriMesh mesh = r.extract_mesh();
  ASSERT_GT(mesh.face_count(), 1000u);
  double sum = 0.0, worst = 0.0;
  // Only where the surface faces the camera within 60 degrees: the projective distance along z
  // over-estimates the true distance toward grazing angles (by 1 / cos), which moves the rim.
  std::size_t checked = 0;
  for (const Vec3f& p : mesh.positions) {
    const Eigen::Vector3d radial = p.cast<double>() - Eigen::Vector3d(0, 0, 0.7);
    if (-radial.normalized().z() < 0.5) continue;
    ++checked;
    const double e = radial.norm() - 0.1;
    sum += e;
    worst = std::max(worst, std::abs(e));
  }
  ASSERT_GT(checked, 1000u);
  const double mean = sum / static_cast<double>(checked);
  EXPECT_LT(std::abs(mean), 0.25 * s.voxel_size_m) << "mean radius error " << mean;
  // A voxel, plus the half millimetre of the depth's rounding (the same in every frame).
  EXPECT_LT(worst, s.voxel_size_m + 0.0005) << "worst radius error " << worst;
  // The faces face outward: away from the centre.
  std::size_t outward = 0;
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    const Vec3d n = face_cross(mesh, f);
    const Vec3d c = mesh.positions[mesh.faces[f][0]].cast<double>() - Eigen::Vector3d(0, 0, 0.7);
    outward += n.dot(c) > 0 ? 1 : 0;
  }
  // All but the rim's few: where the cap's band of negative distance ends at the silhouette.
  EXPECT_GT(static_cast<double>(outward), 0.999 * static_cast<double>(mesh.face_count()));
}

TrajectoryError turn_error(bool turntable) {
  ReconSettings s = small_settings();
  s.turntable = turntable;
  Reconstructor r(s);
  std::vector<Eigen::Isometry3d> truth;
  for (int k = 0; k <= 15; ++k) {
    truth.push_back(orbit(2.0 * k));
    const FrameResult f = r.add_frame(render(lumpy(), truth.back()));
    EXPECT_TRUE(f.tracked) << "frame " << k;
  }
  if (turntable) {
    // The orbit turns about +y, the configured axis is -y (the booth's up in camera coordinates).
    EXPECT_NEAR(r.report().turn_deg, -30.0, 0.5);
  }
  return trajectory_error(r.poses(), truth);
}

TEST(Recon, IcpFollowsATurnAndThePriorHelps) {
  // The lumpy scene turning by 2 degrees a frame for 30 degrees (noise-free, mm-rounded depth),
  // a near body of revolution like a head. Measured: 2.6 mm at worst with the turntable prior,
  // 3.6 mm with plain ICP (both track the first 15 degrees against frame 0's keyframe, which
  // brought plain ICP down from 7.2 mm; before that the prior gave 2.9 mm / 0.27 deg). The bounds
  // hold those with a margin; the sub-millimetre this noise-free scene should allow is not
  // reached yet.
  const TrajectoryError with = turn_error(true);
  const TrajectoryError plain = turn_error(false);
  EXPECT_LT(with.max_m, 0.004);
  EXPECT_LT(with.max_rot_deg, 0.35);
  EXPECT_LT(with.max_m, 0.8 * plain.max_m) << "plain " << plain.max_m;
}

TEST(Recon, PlainIcpRecoversASmallSideStep) {
  // Without the turntable prior: the camera steps 4 mm right and 2 mm down; the pose must be
  // recovered within 0.5 mm where the subject is (at the centres of the scene's balls). Not at the
  // camera centre: the scene is nearly a ball, and turning the camera about the ball's centre
  // changes its depth image only through the small lumps, so the camera centre is the weakly
  // observed part of the pose (measured: 1.3 mm and 0.13 degrees off there, 0.2 mm at the ball).
  ReconSettings s = small_settings();
  s.turntable = false;
  Reconstructor r(s);
  ASSERT_TRUE(r.add_frame(render(lumpy(), Eigen::Isometry3d::Identity())).tracked);
  Eigen::Isometry3d moved = Eigen::Isometry3d::Identity();
  moved.translation() = Eigen::Vector3d(0.004, 0.002, 0.0);
  const FrameResult f = r.add_frame(render(lumpy(), moved));
  ASSERT_TRUE(f.tracked);
  for (const Sphere& ball : lumpy()) {
    // The ball's centre in the second camera's frame, taken to the reference by both poses.
    const Eigen::Vector3d p = moved.inverse() * ball.centre;
    EXPECT_LT((f.pose * p - ball.centre).norm(), 0.0005) << f.pose.translation().transpose();
  }
}

TEST(Recon, SameResultOnOneThreadAndTwo) {
  std::vector<TriMesh> meshes;
  std::vector<Eigen::Isometry3d> last;
  for (int threads : {1, 2}) {
    ReconSettings s = small_settings();
    s.threads = threads;
    Reconstructor r(s);
    for (int k = 0; k < 6; ++k) r.add_frame(render(lumpy(), orbit(3.0 * k)));
    meshes.push_back(r.extract_mesh());
    last.push_back(r.poses().back());
  }
  EXPECT_TRUE(last[0].matrix() == last[1].matrix());
  ASSERT_EQ(meshes[0].positions.size(), meshes[1].positions.size());
  EXPECT_TRUE(meshes[0].positions == meshes[1].positions);
  EXPECT_TRUE(meshes[0].faces == meshes[1].faces);
}

TEST(Recon, RefusesAVolumeOverTheBudgetUpFront) {
  ReconSettings s;
  s.volume_resolution = 512;  // 512^3 voxels * 4 bytes = 512 MiB
  try {
    Reconstructor r(s);
    FAIL() << "no MemoryBudgetError";
  } catch (const MemoryBudgetError& e) {
    EXPECT_NE(std::string(e.what()).find("needs 536870912 bytes"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Reconstructor(ReconSettings{.voxel_size_m = -1.0}), std::invalid_argument);
}

TEST(Recon, RejectsAFrameOfAnotherSize) {
  Reconstructor r(small_settings());
  r.add_frame(render(lumpy(), Eigen::Isometry3d::Identity()));
  DepthImage small;
  small.width = 160;
  small.height = 120;
  small.fx = small.fy = 131.25;
  small.cx = 80;
  small.cy = 60;
  small.depth_mm.assign(160 * 120, 700);
  EXPECT_THROW(r.add_frame(small), std::invalid_argument);
}

// The bundled head at 3 degrees a frame (Kinect v1 noise), recorded through the virtual Kinect at
// width x (width * 3 / 4) and read back from the .oni; trajectory and surface error against the
// ground truth. The virtual Kinect is in the tree: a failure to record fails the test.
struct HeadRun {
  int frames = 0;
  int lost = 0;
  std::int64_t closed_at = -1;  // the frame that closed the loop, -1: none
  std::vector<Eigen::Isometry3d> poses, truth;
  TrajectoryError trajectory;
  OneSidedDistance surface;         // the reconstruction to the truth: how accurate
  OneSidedDistance truth_to_recon;  // the truth to the reconstruction: how much of it is covered
  ReconReport report;
};

// With `settings` for the reconstruction; surface = false leaves the surface error out.
HeadRun head_run(int width, std::int64_t frames, const ReconSettings& settings = {},
                 bool surface = true) {
  HeadRun run;
  const fs::path dir = fs::path(testing::TempDir()) /
                       ("booth-recon-" + std::to_string(::getpid()) + "-" + std::to_string(width));
  fs::create_directories(dir);
  struct Cleanup {
    fs::path p;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(p, ec);
    }
  } cleanup{dir};
  const TriMesh placed =
      device::place_on_turntable(read_mesh(test::data_path("igea-head.ply")), {}, 0.23);
  write_mesh(dir / "placed.ply", placed);
  device::VirtualKinectSettings vk;
  vk.mesh = dir / "placed.ply";
  vk.width = width;
  vk.height = width * 3 / 4;
  vk.degrees_per_frame = 3.0;
  vk.seed = 3;
  device::record_virtual_kinect(vk, dir / "head.oni", frames);
  auto source = device::open_depth_source("oni", {(dir / "head.oni").string()});
  Reconstructor r(settings);
  device::DepthFrame f;
  std::vector<Eigen::Isometry3d>& truth = run.truth;
  while (source->next_frame(f, std::chrono::milliseconds(1000)) == device::FrameStatus::kFrame) {
    DepthImage img{f.width,         f.height,        f.depth_mm,
                   f.intrinsics.fx, f.intrinsics.fy, f.intrinsics.cx,
                   f.intrinsics.cy, f.timestamp_us,  {}};
    const FrameResult result = r.add_frame(img);
    run.lost += result.tracked ? 0 : 1;
    if (result.loop_closed) run.closed_at = f.index;
    truth.push_back(device::camera_to_reference(vk, f.index));
  }
  run.frames = static_cast<int>(truth.size());
  run.poses = r.poses();
  run.trajectory = trajectory_error(r.poses(), truth);
  run.report = r.report();
  if (!surface) return run;
  // Surface: the reconstruction against the head as placed in the reference frame.
  TriMesh gt = placed;
  const Eigen::Isometry3f to_ref =
      (device::world_to_camera(vk) * device::subject_to_world(vk, 0)).cast<float>();
  for (auto& p : gt.positions) p = to_ref * p;
  const TriMesh mesh = r.extract_mesh();
  if (!mesh.empty()) {
    SurfaceDistanceParams sp;
    sp.samples = 20000;
    sp.include_vertices = false;
    run.surface = one_sided_distance(mesh, TriangleBvh(gt), sp);
    run.truth_to_recon = one_sided_distance(gt, TriangleBvh(mesh), sp);
  }
  std::printf(
      "head run %dx%d: trajectory rms %.2f max %.2f mm; recon->truth mean %.3f rms %.3f "
      "mm; truth->recon mean %.3f rms %.3f max %.2f mm\n",
      width, width * 3 / 4, 1e3 * run.trajectory.rms_m, 1e3 * run.trajectory.max_m,
      1e3 * run.surface.mean, 1e3 * run.surface.rms, 1e3 * run.truth_to_recon.mean,
      1e3 * run.truth_to_recon.rms, 1e3 * run.truth_to_recon.max);
  return run;
}

// One turn at 320x240 (120 frames).
TEST(Recon, HeadTurnMatchesTheGroundTruth) {
  const HeadRun run = head_run(320, 120);
  ASSERT_EQ(run.frames, 120);
  EXPECT_EQ(run.lost, 0);
  // Issue 4's target is 5 mm over one turn; measured (24 December) 3.2 mm RMS, 5.6 mm at worst.
  EXPECT_LT(run.trajectory.rms_m, 0.005) << "max " << run.trajectory.max_m;
  EXPECT_LT(run.trajectory.max_m, 0.008);
  // Both directions, bound at about 1.8 times what was measured (24 December): the
  // reconstruction against the truth (how accurate: 0.30 mm mean, 0.41 mm RMS; issue 4's target
  // 1.0 / 1.5 mm) and the truth against the reconstruction (how much of the head it covers: 0.61
  // mm mean, 1.9 mm RMS; a reconstruction of part of the head fails here, not above).
  EXPECT_GT(run.surface.samples, 0u);
  EXPECT_LT(run.surface.mean, 0.00055);
  EXPECT_LT(run.surface.rms, 0.00075);
  EXPECT_LT(run.truth_to_recon.mean, 0.0011);
  EXPECT_LT(run.truth_to_recon.rms, 0.0035);
  EXPECT_LE(run.report.volume_bytes, std::size_t{64} << 20);
}

// Loop closure (recon.hpp, step 5) over the same turn as above, with it and without. The turn
// reaches loop_closure_deg (330) at frame 111 (333 degrees), which is registered against frame 0
// and closes the loop. Measured here: drift -0.67 degrees; the trajectory with the drift spread
// over it 3.2 mm RMS and 5.6 mm at worst, against 5.2 and 8.1 mm without.
// Not checked, because the closure does not do it: that the end of the turn comes back nearer to
// its start. The closing frame's registration against frame 0, 27 degrees away, overshoots: that
// frame's camera is 0.30 degrees ahead in turn without closure (3.9 mm from the truth) and 0.37
// behind with it (4.0 mm); closing at 355 degrees instead left 0.08 degrees (0.3 mm). And the
// frames after it, tracked against the volume integrated at the drifted poses (it is not
// re-integrated), follow the volume back: the last frame is 4.7 mm off with closure, 4.9 without.
TEST(Recon, HeadTurnClosesTheLoopAndClosingLowersTheTrajectoryError) {
  ReconSettings open;
  open.loop_closure = false;
  const HeadRun closed = head_run(320, 120, ReconSettings{}, false);
  const HeadRun plain = head_run(320, 120, open, false);
  ASSERT_EQ(closed.frames, 120);
  ASSERT_EQ(plain.frames, 120);
  EXPECT_EQ(closed.lost, 0);
  EXPECT_EQ(plain.lost, 0);

  EXPECT_TRUE(closed.report.loop_closed) << closed.report.note;
  EXPECT_EQ(closed.closed_at, 111);  // the first frame at 330 degrees or more
  EXPECT_GT(std::abs(closed.report.loop_drift_deg), 0.0);
  EXPECT_LT(std::abs(closed.report.loop_drift_deg), 1.0);
  EXPECT_FALSE(plain.report.loop_closed);
  EXPECT_EQ(plain.closed_at, -1);
  EXPECT_EQ(plain.report.loop_drift_deg, 0.0);

  // The closing frame's camera against the truth: within the 5 mm over one turn.
  const auto k = static_cast<std::size_t>(closed.closed_at);
  ASSERT_LT(k, closed.poses.size());
  const TrajectoryError end_closed = trajectory_error({closed.poses[k]}, {closed.truth[k]});
  const TrajectoryError end_plain = trajectory_error({plain.poses[k]}, {plain.truth[k]});
  EXPECT_LT(end_closed.max_m, 0.005);
  // The whole trajectory, with the drift spread over it.
  EXPECT_LT(closed.trajectory.rms_m, 0.8 * plain.trajectory.rms_m)
      << "closed " << closed.trajectory.rms_m << " m, plain " << plain.trajectory.rms_m << " m";
  EXPECT_LT(closed.trajectory.max_m, plain.trajectory.max_m);
  std::printf(
      "loop closed at frame %zu, drift %.2f deg: that frame %.2f mm (plain %.2f mm); trajectory "
      "%.2f mm RMS, %.2f max (plain %.2f, %.2f)\n",
      k, closed.report.loop_drift_deg, 1e3 * end_closed.max_m, 1e3 * end_plain.max_m,
      1e3 * closed.trajectory.rms_m, 1e3 * closed.trajectory.max_m, 1e3 * plain.trajectory.rms_m,
      1e3 * plain.trajectory.max_m);
}

// The booth's default camera mode, 640x480, over the first 105 degrees (36 frames: past the axis
// estimate at 90). Tracking runs on the input reduced to 320x240 against the raycast at that
// size; until the raycast's zero crossing was interpolated from the samples that found it, the
// one-frame model at 640x480 had holes on 60% of the head and every frame after the first lost
// track (24% ICP inliers against the 25% needed). Measured (24 December): no loss, 2.0 mm RMS and
// 3.4 mm at worst, 0.19 mm mean and 0.24 mm RMS from the reconstruction to the truth, and from
// the truth to it 12 mm mean and 23 mm RMS (105 degrees of the turn see only part of the head);
// bound at about 1.8 times those.
TEST(Recon, HeadTurnAt640x480MatchesTheGroundTruth) {
  const HeadRun run = head_run(640, 36);
  ASSERT_EQ(run.frames, 36);
  EXPECT_EQ(run.lost, 0);
  EXPECT_LT(run.trajectory.rms_m, 0.004) << "max " << run.trajectory.max_m;
  EXPECT_LT(run.trajectory.max_m, 0.006);
  EXPECT_TRUE(run.report.axis_estimated) << run.report.note;
  EXPECT_GT(run.surface.samples, 0u);
  EXPECT_LT(run.surface.mean, 0.00035);
  EXPECT_LT(run.surface.rms, 0.00045);
  EXPECT_LT(run.truth_to_recon.mean, 0.020);
  EXPECT_LT(run.truth_to_recon.rms, 0.040);
}

}  // namespace
}  // namespace booth::core
