// SPDX-License-Identifier: Apache-2.0
// The start button's gestures (gestures.hpp) against a fake clock.

#include <gtest/gtest.h>

#include <chrono>

#include "booth/ui/gestures.hpp"

namespace {

using booth::ui::Gesture;
using booth::ui::GestureRecognizer;
using std::chrono::milliseconds;

TEST(Gestures, ShortPressOnRelease) {
  GestureRecognizer g;
  EXPECT_EQ(g.on_edge(true, milliseconds{1000}), std::nullopt);
  EXPECT_EQ(g.on_tick(milliseconds{1500}), std::nullopt);
  EXPECT_EQ(g.on_edge(false, milliseconds{1200 + 1000}), Gesture::kPress);  // held 1.2 s < 2 s
}

TEST(Gestures, LongPressWhileHeldOnce) {
  GestureRecognizer g;
  g.on_edge(true, milliseconds{0});
  EXPECT_EQ(g.on_tick(milliseconds{1999}), std::nullopt);
  EXPECT_EQ(g.on_tick(milliseconds{2000}), Gesture::kLongPress);  // at exactly long_press
  EXPECT_EQ(g.on_tick(milliseconds{2500}), std::nullopt);         // once
  EXPECT_EQ(g.on_edge(false, milliseconds{3000}), std::nullopt);  // the release adds nothing
  // The next press is new.
  g.on_edge(true, milliseconds{4000});
  EXPECT_EQ(g.on_edge(false, milliseconds{4100}), Gesture::kPress);
}

TEST(Gestures, LongReleaseWithoutTickIsStillLong) {
  GestureRecognizer g;
  g.on_edge(true, milliseconds{0});
  EXPECT_EQ(g.on_edge(false, milliseconds{2500}), Gesture::kLongPress);
}

TEST(Gestures, RepeatedEdgesAndStrayReleasesAreIgnored) {
  GestureRecognizer g({milliseconds{500}});
  EXPECT_EQ(g.on_edge(false, milliseconds{0}), std::nullopt);  // release without a press
  g.on_edge(true, milliseconds{100});
  EXPECT_EQ(g.on_edge(true, milliseconds{550}), std::nullopt);   // repeated: keeps the first time
  EXPECT_EQ(g.on_tick(milliseconds{600}), Gesture::kLongPress);  // 500 ms after the first edge
  EXPECT_EQ(g.on_tick(milliseconds{10000}), std::nullopt);
}

TEST(Gestures, TickWhileReleasedDoesNothing) {
  GestureRecognizer g;
  EXPECT_EQ(g.on_tick(milliseconds{100000}), std::nullopt);
}

}  // namespace
