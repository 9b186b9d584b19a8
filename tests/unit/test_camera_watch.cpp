// SPDX-License-Identifier: Apache-2.0
// The camera watch: the sim twin fully; the libusb backend starts, reports what is plugged in
// (nothing, in CI) and stops cleanly; a hardware test that skips visibly without a known camera.

#include "booth/device/camera_watch.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <regex>
#include <thread>

namespace booth::device {
namespace {

using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

TEST(CameraWatch, KnownIdsAreTheIssuesList) {
  const auto& ids = known_depth_cameras();
  ASSERT_EQ(ids.size(), 5U);
  EXPECT_EQ(ids[0].vendor, 0x045e);
  EXPECT_EQ(ids[0].product, 0x02ae);
  EXPECT_EQ(ids[1].product, 0x0600);
  EXPECT_EQ(ids[2].product, 0x0601);
  EXPECT_EQ(ids[3].product, 0x0609);
  EXPECT_EQ(ids[4].vendor, 0x2bc5);
  EXPECT_EQ(ids[4].product, 0xffff);
}

TEST(CameraWatch, UnknownBackendListsTheNames) {
  try {
    (void)open_camera_watch("v4l2");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "camera watch 'v4l2': unknown backend (available: libusb, sim)");
  }
}

TEST(CameraWatchSim, PlugAndUnplugFireOnChangeOncePerChange) {
  auto w = open_camera_watch("sim", false);
  EXPECT_FALSE(w->presence().present);
  EXPECT_EQ(w->presence().description, "");
  std::vector<CameraPresence> seen;
  w->on_change([&](const CameraPresence& p) { seen.push_back(p); });
  sim_set_present(*w, true);
  sim_set_present(*w, true);  // no change
  sim_set_present(*w, false);
  ASSERT_EQ(seen.size(), 2U);
  EXPECT_TRUE(seen[0].present);
  EXPECT_EQ(seen[0].description, "045e:02ae bus 0 device 0 (sim)");
  EXPECT_FALSE(seen[1].present);
}

TEST(CameraWatchSim, ResetCountsAndSucceedsOnlyWhenPresent) {
  auto w = open_camera_watch("sim");
  EXPECT_TRUE(w->presence().present);
  EXPECT_EQ(sim_reset_count(*w), 0);
  EXPECT_TRUE(w->reset());
  sim_set_present(*w, false);
  EXPECT_FALSE(w->reset());
  EXPECT_EQ(sim_reset_count(*w), 2);
}

TEST(CameraWatchLibusb, SimOnlyCallsRefuseIt) {
  auto w = open_camera_watch("libusb");
  EXPECT_THROW(sim_set_present(*w, true), std::invalid_argument);
  EXPECT_THROW((void)sim_reset_count(*w), std::invalid_argument);
}

TEST(CameraWatchLibusb, StartsReportsAndStopsCleanly) {
  for (int round = 0; round < 3; ++round) {
    auto w = open_camera_watch("libusb");
    std::atomic<int> changes{0};
    w->on_change([&](const CameraPresence&) { ++changes; });
    const CameraPresence p = w->presence();
    if (p.present) {
      EXPECT_TRUE(std::regex_match(
          p.description, std::regex(R"([0-9a-f]{4}:[0-9a-f]{4} bus \d+ device \d+ \(.+\))")))
          << p.description;
    } else {
      EXPECT_EQ(p.description, "");
      EXPECT_FALSE(w->reset());  // nothing to reset
    }
    std::this_thread::sleep_for(milliseconds(50));
    const auto t0 = Clock::now();
    w.reset();  // joins the event thread
    EXPECT_LT(Clock::now() - t0, std::chrono::seconds(2));
    EXPECT_EQ(changes.load(),
              0);  // nothing was plugged in meanwhile (the initial state is not one)
  }
}

TEST(CameraWatchLibusb, KnownCameraIsPresentAndResets) {
  auto w = open_camera_watch("libusb");
  const CameraPresence p = w->presence();
  if (!p.present) {
    GTEST_SKIP() << "no known depth camera on USB (Kinect 045e:02ae, PrimeSense/Asus 1d27:0600/"
                    "0601/0609, Orbbec 2bc5:*)";
  }
  std::cerr << "camera: " << p.description << "\n";
  EXPECT_TRUE(w->reset()) << p.description;
}

TEST(CameraScript, EventsInOrderWithTheirTimes) {
  EXPECT_TRUE(parse_camera_script("").empty());
  EXPECT_TRUE(parse_camera_script("  ").empty());
  const auto e = parse_camera_script("absent@0s, present@2.5s,unplug@3000ms,plug@4s");
  ASSERT_EQ(e.size(), 4U);
  EXPECT_FALSE(e[0].present);
  EXPECT_EQ(e[0].at, milliseconds(0));
  EXPECT_TRUE(e[1].present);
  EXPECT_EQ(e[1].at, milliseconds(2500));
  EXPECT_FALSE(e[2].present);
  EXPECT_EQ(e[2].at, milliseconds(3000));
  EXPECT_TRUE(e[3].present);
  EXPECT_EQ(e[3].at, milliseconds(4000));
}

TEST(CameraScript, BadScriptsNameTheEventAndTheReason) {
  auto message = [](const char* script) -> std::string {
    try {
      (void)parse_camera_script(script);
    } catch (const CameraWatchError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_EQ(
      message("absent@x"),
      "camera-sim script \"absent@x\": event 1 \"absent@x\": the time needs a unit (ms or s)");
  EXPECT_EQ(message("present@1s,gone@2s"),
            "camera-sim script \"present@1s,gone@2s\": event 2 \"gone@2s\": unknown action "
            "(present, plug, absent, unplug)");
  EXPECT_EQ(message("present@2s,absent@1s"),
            "camera-sim script \"present@2s,absent@1s\": event 2 \"absent@1s\": events out of "
            "time order");
  EXPECT_EQ(message("present@1s,"), "camera-sim script \"present@1s,\": event 2 \"\": empty event");
  EXPECT_EQ(message("present"),
            "camera-sim script \"present\": event 1 \"present\": no time (expected ACTION@TIME, "
            "e.g. absent@0s)");
  EXPECT_EQ(message("absent@-1s"),
            "camera-sim script \"absent@-1s\": event 1 \"absent@-1s\": bad time \"-1\"");
}

}  // namespace
}  // namespace booth::device
