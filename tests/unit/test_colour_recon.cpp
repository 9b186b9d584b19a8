// SPDX-License-Identifier: Apache-2.0
// Colour through the reconstruction (issue 17, core/recon.hpp "Colour"): a painted head turning
// on the virtual Kinect, recorded with its colour camera by OpenNI2's Recorder, reconstructed
// with colour fused per voxel; its colour error against the painted truth (CIELAB dE76 at each
// vertex against the truth's colour at the closest point), weighted against plain averaging,
// blurred and colourless frames left out and counted, the colour volume in the memory budget.

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <vector>

#include "booth/core/colour.hpp"
#include "booth/core/head_frame.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/paint.hpp"
#include "booth/core/recon.hpp"
#include "booth/core/simplify.hpp"
#include "booth/device/depth_source.hpp"
#include "booth/device/virtual_kinect.hpp"
#include "daemon/pipeline.hpp"
#include "test_support.hpp"

namespace booth::core {
namespace {

namespace fs = std::filesystem;

const fs::path& temp_dir() {
  static const test::ScratchDir dir("booth-colour-recon-");
  return dir.path;
}

// One painted head turning once (60 frames at 6 degrees, 320x240), and its truth in the
// reference frame (the first camera's) with its colours.
struct Scan {
  fs::path recording;
  TriMesh truth;
  VertexColours truth_colours;
};

Scan painted_scan(const std::string& palette) {
  Scan scan;
  TriMesh mesh = read_mesh(test::data_path("igea-head.ply"));
  HeadFrameParams params;
  params.up_hint = Vec3d::UnitY();
  params.viewpoint = Vec3d(0.0, 0.0, 10.0);
  scan.truth_colours =
      paint_head(mesh, head_frame(mesh, params).frame, head_palette(palette)).colours;
  const TriMesh placed = device::place_on_turntable(std::move(mesh), {}, 0.23);
  const fs::path placed_path = temp_dir() / (palette + "-placed.ply");
  write_coloured_mesh(placed_path, placed, scan.truth_colours);
  device::VirtualKinectSettings s;
  s.mesh = placed_path;
  s.width = 320;
  s.height = 240;
  s.degrees_per_frame = 6.0;
  s.colour = true;
  scan.recording = temp_dir() / (palette + ".oni");
  (void)device::record_virtual_kinect(s, scan.recording, 60);
  const Eigen::Isometry3f to_ref =
      (device::world_to_camera(s) * device::subject_to_world(s, 0)).cast<float>();
  scan.truth = placed;
  for (auto& p : scan.truth.positions) p = to_ref * p;
  return scan;
}

const Scan& light_scan() {
  static const Scan scan = painted_scan("light");
  return scan;
}

// What a frame's colour image is changed into before the reconstruction sees it.
using FrameEdit = std::function<void(std::int64_t index, ColourImage& colour)>;

struct ColourRun {
  TriMesh mesh;
  VertexColours colours;
  ReconReport report;
};

ColourRun reconstruct(const Scan& scan, ReconSettings s, const FrameEdit& edit = {}) {
  auto source = device::open_depth_source("oni", {scan.recording.string()});
  const device::ColourCamera camera = *source->info().colour;
  s.volume_resolution = 200;
  s.fuse_colour = true;
  Reconstructor recon(s);
  device::DepthFrame frame;
  DepthImage image;
  while (source->next_frame(frame, std::chrono::milliseconds(0)) == device::FrameStatus::kFrame) {
    firmware::to_depth_image(frame, image, &camera);
    if (edit) edit(frame.index, image.colour);
    (void)recon.add_frame(image);
  }
  ColourRun run;
  run.mesh = recon.extract_mesh();
  run.colours = recon.extract_colours(run.mesh);
  run.report = recon.report();
  return run;
}

ColourError error_of(const ColourRun& run, const Scan& scan) {
  return colour_error(run.mesh, run.colours, scan.truth, scan.truth_colours);
}

// A 5x5 box blur of the image, as a frame taken while the head moved would look.
void blur(ColourImage& c) {
  const std::vector<std::uint8_t> in = c.rgb;
  for (int y = 0; y < c.height; ++y) {
    for (int x = 0; x < c.width; ++x) {
      for (int ch = 0; ch < 3; ++ch) {
        int sum = 0, n = 0;
        for (int dy = -2; dy <= 2; ++dy) {
          for (int dx = -2; dx <= 2; ++dx) {
            const int u = std::clamp(x + dx, 0, c.width - 1),
                      v = std::clamp(y + dy, 0, c.height - 1);
            sum += in[3 * (static_cast<std::size_t>(v) * c.width + u) + ch];
            ++n;
          }
        }
        c.rgb[3 * (static_cast<std::size_t>(y) * c.width + x) + ch] =
            static_cast<std::uint8_t>(sum / n);
      }
    }
  }
}

TEST(ColourRecon, APaintedHeadComesBackInItsColours) {
  const ColourRun weighted = reconstruct(light_scan(), ReconSettings{});
  ASSERT_EQ(weighted.colours.size(), weighted.mesh.vertex_count());
  EXPECT_EQ(weighted.report.colour_frames, 60);
  EXPECT_EQ(weighted.report.colour_missing_frames, 0);
  EXPECT_EQ(weighted.report.colour_bricks_dropped, 0);
  const ColourError e = error_of(weighted, light_scan());
  // Issue 17's targets: median <= 6, 90th percentile <= 15.
  EXPECT_LE(e.median, 6.0);
  EXPECT_LE(e.p90, 15.0);
  ReconSettings plain;
  plain.colour_fusion = ColourFusion::kPlain;
  const ColourError p = error_of(reconstruct(light_scan(), plain), light_scan());
  std::printf(
      "colour error, light palette, 60 frames: weighted median %.2f p90 %.2f; plain "
      "median %.2f p90 %.2f\n",
      e.median, e.p90, p.median, p.p90);
  // The camera's exposure and white balance drift over the turn: matching them does better.
  EXPECT_LT(e.median, p.median);
}

TEST(ColourRecon, BlurredFramesAreLeftOutAndCounted) {
  const FrameEdit blur_every_fifth = [](std::int64_t k, ColourImage& c) {
    if (k % 5 == 3) blur(c);
  };
  const ColourRun run = reconstruct(light_scan(), ReconSettings{}, blur_every_fifth);
  // Frames 3, 8, ..., 58: twelve, of which the first (frame 3) comes before the blur test has
  // five frames to compare with.
  EXPECT_GE(run.report.colour_blurred_frames, 11);
  EXPECT_LE(run.report.colour_blurred_frames, 12);
  EXPECT_EQ(run.report.colour_frames + run.report.colour_blurred_frames, 60);
  ReconSettings keep;
  keep.colour_blur_ratio = 0.0;
  const ColourRun kept = reconstruct(light_scan(), keep, blur_every_fifth);
  EXPECT_EQ(kept.report.colour_blurred_frames, 0);
  EXPECT_LE(error_of(run, light_scan()).p90, error_of(kept, light_scan()).p90);
}

TEST(ColourRecon, FramesWithoutColourAreCountedAndAllWithoutLeaveItGrey) {
  const ColourRun some =
      reconstruct(light_scan(), ReconSettings{}, [](std::int64_t k, ColourImage& c) {
        if (k % 2 == 1) c.rgb.clear();
      });
  EXPECT_EQ(some.report.colour_missing_frames, 30);
  EXPECT_EQ(some.report.colour_frames, 30);
  EXPECT_LE(error_of(some, light_scan()).median, 6.0);
  const ColourRun none = reconstruct(light_scan(), ReconSettings{},
                                     [](std::int64_t, ColourImage& c) { c.rgb.clear(); });
  EXPECT_TRUE(none.colours.empty());
  EXPECT_EQ(none.report.colour_missing_frames, 60);
}

TEST(ColourRecon, TheColourVolumeCountsInTheMemoryBudget) {
  ReconSettings s;
  const std::size_t grey = Reconstructor::memory_bytes(s, 640, 480);
  s.fuse_colour = true;
  const std::size_t coloured = Reconstructor::memory_bytes(s, 640, 480);
  EXPECT_GT(coloured, grey + (std::size_t{13} << 20));  // 6750 bricks of 2 KiB, and more
  s.memory_budget_bytes = coloured - 1;
  try {
    (void)Reconstructor(s);
    Reconstructor r(s);
    DepthImage f;
    f.width = 640;
    f.height = 480;
    f.depth_mm.assign(640 * 480, 0);
    f.fx = f.fy = 525;
    f.cx = 320;
    f.cy = 240;
    (void)r.add_frame(f);
    ADD_FAILURE() << "no budget error";
  } catch (const MemoryBudgetError& e) {
    EXPECT_NE(std::string(e.what()).find("over the memory budget"), std::string::npos) << e.what();
  }
}

TEST(ColourRecon, SameColoursOnOneThreadAndTwo) {
  ReconSettings one;
  one.threads = 1;
  ReconSettings two;
  two.threads = 2;
  EXPECT_EQ(reconstruct(light_scan(), one).colours, reconstruct(light_scan(), two).colours);
}

}  // namespace
}  // namespace booth::core
