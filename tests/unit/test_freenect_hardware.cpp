// SPDX-License-Identifier: Apache-2.0
// The "freenect" depth source on a real Xbox Kinect v1, when one is attached; skips visibly
// otherwise (and under fakenect, which always pretends to have a device).

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>

#include "booth/device/depth_source.hpp"

namespace booth {
namespace {

TEST(FreenectHardware, DeliversMillimetreDepthAndUpFromAKinect) {
  std::ifstream maps("/proc/self/maps");
  const std::string all{std::istreambuf_iterator<char>(maps), std::istreambuf_iterator<char>()};
  if (std::getenv("FAKENECT_PATH") != nullptr || all.find("/fakenect/") != std::string::npos) {
    GTEST_SKIP() << "fakenect is loaded or FAKENECT_PATH is set: this test wants real hardware";
  }
  std::unique_ptr<device::DepthSource> src;
  try {
    src = device::open_depth_source("freenect", {});
  } catch (const device::DepthSourceError& e) {
    GTEST_SKIP() << "no Kinect v1 attached: " << e.what();
  }
  EXPECT_FALSE(src->info().is_recording);
  EXPECT_EQ(src->info().width, 640);
  EXPECT_DOUBLE_EQ(src->info().intrinsics.fx, 525.0);  // registered depth
  // Registered depth is in the RGB camera's image: the colour camera is the identity.
  ASSERT_TRUE(src->info().colour.has_value()) << "no RGB stream";
  EXPECT_EQ(src->info().colour->translation, (std::array<double, 3>{0, 0, 0}));
  device::DepthFrame f;
  int frames = 0, valid = 0, paired = 0;
  for (int i = 0; i < 60 && frames < 10; ++i) {
    if (src->next_frame(f, std::chrono::milliseconds(500)) != device::FrameStatus::kFrame) continue;
    ++frames;
    paired += f.colour_status == device::ColourStatus::kPaired ? 1 : 0;
    for (std::uint16_t d : f.depth_mm) valid += (d >= 400 && d <= 10000) ? 1 : 0;
  }
  EXPECT_EQ(frames, 10);
  EXPECT_GT(valid, 0);
  EXPECT_GT(paired, 0) << "no depth frame came with its colour frame";
  ASSERT_TRUE(src->info().up.has_value()) << "no accelerometer reading";
  const auto up = *src->info().up;
  // Printed so that the accelerometer's axes can be checked by eye with the Kinect level.
  std::printf("up from the accelerometer: (%.3f, %.3f, %.3f)\n", up[0], up[1], up[2]);
}

}  // namespace
}  // namespace booth
