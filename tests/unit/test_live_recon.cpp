// SPDX-License-Identifier: Apache-2.0
// The reconstruction beside the capture (firmware/src/daemon/live_recon.hpp) and its continuation
// from the recording (integrate_recording): whatever the live part reached, kept up or fell
// behind, the volume ends up exactly as the reconstruction of the recording alone; a frame the
// capture loop missed is left out like a dropped frame; a recording that does not hold the live
// frames is refused. The frames are a real .oni of the bundled head on the virtual Kinect.

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "booth/core/mesh_io.hpp"
#include "booth/core/recon.hpp"
#include "booth/device/depth_source.hpp"
#include "booth/device/virtual_kinect.hpp"
#include "daemon/live_recon.hpp"
#include "daemon/pipeline.hpp"
#include "test_support.hpp"

namespace booth::firmware {
namespace {

namespace fs = std::filesystem;

constexpr int kFrames = 24;
const std::atomic<bool> kNoCancel{false};

class LiveRecon : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::path(testing::TempDir()) / ("booth-live-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    const core::TriMesh placed =
        device::place_on_turntable(core::read_mesh(test::data_path("igea-head.ply")), {}, 0.23);
    core::write_mesh(dir_ / "placed.ply", placed);
    device::VirtualKinectSettings vk;
    vk.mesh = dir_ / "placed.ply";
    vk.width = 320;
    vk.height = 240;
    vk.degrees_per_frame = 4.0;
    vk.seed = 5;
    // The virtual Kinect is in the tree: a failure to record fails every test of the suite.
    device::record_virtual_kinect(vk, dir_ / "turn.oni", kFrames);
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  static std::unique_ptr<device::DepthSource> recording() {
    return device::open_depth_source("oni", {(dir_ / "turn.oni").string()});
  }
  static std::vector<device::DepthFrame> frames() {
    std::vector<device::DepthFrame> out;
    auto source = recording();
    device::DepthFrame f;
    while (source->next_frame(f, std::chrono::milliseconds(0)) == device::FrameStatus::kFrame) {
      out.push_back(f);
    }
    return out;
  }
  static core::ReconSettings settings() {
    core::ReconSettings s;
    s.volume_resolution = 192;  // 0.24 m at 1.25 mm: the head
    return s;
  }
  // The volume's surface and the last pose: what "the same reconstruction" means here.
  struct Result {
    core::TriMesh mesh;
    Eigen::Matrix4d last_pose;
    int frames = 0;
  };
  static Result result(const core::Reconstructor& r) {
    return {r.extract_mesh(), r.poses().back().matrix(), static_cast<int>(r.poses().size())};
  }
  static Result offline(int leave_out = -1) {
    core::Reconstructor r(settings());
    core::DepthImage img;
    for (const device::DepthFrame& f : frames()) {
      if (f.index == leave_out) continue;
      to_depth_image(f, img);
      (void)r.add_frame(img);
    }
    return result(r);
  }
  static void expect_same(const Result& a, const Result& b) {
    EXPECT_EQ(a.frames, b.frames);
    EXPECT_TRUE(a.last_pose == b.last_pose);
    ASSERT_EQ(a.mesh.positions.size(), b.mesh.positions.size());
    EXPECT_TRUE(a.mesh.positions == b.mesh.positions);
    EXPECT_TRUE(a.mesh.faces == b.mesh.faces);
  }
  // The live part fed `offered` (in order), then continued from the recording.
  static Result live_then_recording(const std::vector<device::DepthFrame>& offered,
                                    std::size_t buffers, LiveReconstruction::Handover* seen) {
    LiveReconstruction live(settings(), buffers, 320, 240);
    for (const device::DepthFrame& f : offered) live.offer(f);
    LiveReconstruction::Handover h = live.finish(kNoCancel);
    EXPECT_TRUE(h.error.empty()) << h.error;
    EXPECT_NE(h.recon, nullptr);
    if (!h.recon) return {};
    const std::atomic<bool> cancel{false};
    auto source = recording();
    EXPECT_TRUE(integrate_recording(*source, *h.recon, &h.hashes, cancel, {}));
    Result r = result(*h.recon);
    *seen = std::move(h);
    return r;
  }

  static inline fs::path dir_;
};

TEST_F(LiveRecon, KeptUpIsTheReconstructionOfTheRecording) {
  const std::vector<device::DepthFrame> all = frames();
  ASSERT_EQ(all.size(), static_cast<std::size_t>(kFrames));
  LiveReconstruction::Handover h;
  const Result live = live_then_recording(all, all.size(), &h);
  EXPECT_FALSE(h.fell_behind);
  EXPECT_EQ(h.offered, kFrames);
  EXPECT_EQ(h.hashes.size(), all.size());  // every frame integrated beside the capture
  expect_same(live, offline());
}

TEST_F(LiveRecon, FellBehindGoesOnFromTheRecordingToTheSameVolume) {
  const std::vector<device::DepthFrame> all = frames();
  LiveReconstruction::Handover h;
  const Result live = live_then_recording(all, 2, &h);  // offered far faster than integrated
  EXPECT_TRUE(h.fell_behind);
  EXPECT_GE(h.hashes.size(), 1u);
  EXPECT_LT(h.hashes.size(), all.size());
  for (std::size_t k = 0; k < h.hashes.size(); ++k) {
    EXPECT_EQ(h.hashes[k], frame_hash(all[k].depth_mm)) << "the live frames are the first ones";
  }
  expect_same(live, offline());
}

TEST_F(LiveRecon, AFrameTheCaptureMissedIsLeftOutLikeADroppedOne) {
  std::vector<device::DepthFrame> read = frames();
  read.erase(read.begin() + 7);  // the recorder kept it, the capture loop never read it
  LiveReconstruction::Handover h;
  const Result live = live_then_recording(read, read.size(), &h);
  EXPECT_EQ(h.hashes.size(), read.size());
  expect_same(live, offline(7));
}

TEST_F(LiveRecon, ARecordingWithoutTheLiveFramesIsRefused) {
  std::vector<device::DepthFrame> read = frames();
  std::swap(read[3], read[4]);  // out of the recording's order
  LiveReconstruction live(settings(), read.size(), 320, 240);
  for (const device::DepthFrame& f : read) live.offer(f);
  LiveReconstruction::Handover h = live.finish(kNoCancel);
  ASSERT_NE(h.recon, nullptr);
  const std::atomic<bool> cancel{false};
  auto source = recording();
  EXPECT_FALSE(integrate_recording(*source, *h.recon, &h.hashes, cancel, {}));
}

TEST_F(LiveRecon, AFrameOfAnotherSizeEndsTheLivePartWithItsReason) {
  std::vector<device::DepthFrame> read = frames();
  read[2].width = 160;  // the reconstruction refuses it
  read[2].height = 120;
  read[2].depth_mm.resize(160 * 120);
  LiveReconstruction live(settings(), read.size(), 320, 240);
  for (const device::DepthFrame& f : read) live.offer(f);
  const LiveReconstruction::Handover h = live.finish(kNoCancel);
  EXPECT_FALSE(h.error.empty());
  EXPECT_EQ(h.recon, nullptr);  // the reconstruct step starts over from the recording
}

TEST_F(LiveRecon, ACancelStopsTheWaitAndHandsOverNothing) {
  const std::vector<device::DepthFrame> all = frames();
  LiveReconstruction live(settings(), all.size(), 320, 240);
  for (const device::DepthFrame& f : all) live.offer(f);
  const std::atomic<bool> cancel{true};
  std::int64_t told = -1;
  const LiveReconstruction::Handover h = live.finish(cancel, [&](std::int64_t n) { told = n; });
  EXPECT_EQ(h.error, "cancelled");
  EXPECT_EQ(h.recon, nullptr);
  EXPECT_LT(h.hashes.size(), all.size());  // it did not wait for the queue
}

TEST_F(LiveRecon, TheWaitReportsEveryTenthFrame) {
  const std::vector<device::DepthFrame> all = frames();
  LiveReconstruction live(settings(), all.size(), 320, 240);
  for (const device::DepthFrame& f : all) live.offer(f);
  std::vector<std::int64_t> told;
  const LiveReconstruction::Handover h =
      live.finish(kNoCancel, [&](std::int64_t n) { told.push_back(n); });
  ASSERT_EQ(h.hashes.size(), all.size());
  for (std::size_t k = 1; k < told.size(); ++k) EXPECT_GT(told[k] / 10, told[k - 1] / 10);
  ASSERT_FALSE(told.empty());  // 24 frames queued at once: the wait sees 10 and 20 pass
  EXPECT_GE(told.back(), 20);
}

}  // namespace
}  // namespace booth::firmware
