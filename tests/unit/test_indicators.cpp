// SPDX-License-Identifier: Apache-2.0
// The LED patterns (indicators.hpp) against a fake clock: the time is a plain argument, so each
// test steps it by hand and checks the levels at the edges the table defines.

#include <gtest/gtest.h>

#include <chrono>
#include <set>
#include <string>

#include "booth/ui/indicators.hpp"

namespace {

using booth::ui::ErrorCode;
using booth::ui::Indication;
using booth::ui::IndicatorState;
using booth::ui::LedLevels;
using std::chrono::milliseconds;
using std::chrono::nanoseconds;

// The fake clock: milliseconds since the state was entered, as led_levels takes them.
LedLevels at(const IndicatorState& s, std::int64_t ms) {
  return booth::ui::led_levels(s, milliseconds{ms});
}

// Counts rising edges of one LED over [0, ms) sampled every millisecond.
int rising_edges(const IndicatorState& s, std::size_t led, std::int64_t ms) {
  int edges = 0;
  bool before = false;
  for (std::int64_t t = 0; t < ms; ++t) {
    const bool now = at(s, t)[led];
    if (now && !before) ++edges;
    before = now;
  }
  return edges;
}

TEST(Indicators, IdleBlinksReadySlowly) {
  const IndicatorState idle{Indication::kIdle};
  // 2000 ms period, 50 % duty: lit on [0, 1000), dark on [1000, 2000).
  EXPECT_EQ(at(idle, 0), (LedLevels{true, false, false}));
  EXPECT_EQ(at(idle, 999), (LedLevels{true, false, false}));
  EXPECT_EQ(at(idle, 1000), (LedLevels{false, false, false}));
  EXPECT_EQ(at(idle, 2000), (LedLevels{true, false, false}));
  EXPECT_EQ(rising_edges(idle, booth::ui::kReadyLed, 10000), 5);
}

TEST(Indicators, AChosenBodyBlinksItsPlaceOnTheReadyLed) {
  IndicatorState done{Indication::kDone};
  done.choice_blinks = 3;
  done.choice_at = milliseconds{5000};
  // Before the choice: Done's solid green; then 400 ms dark and 3 quick blinks (150 on, 150 off).
  EXPECT_EQ(at(done, 4999), (LedLevels{true, false, false}));
  EXPECT_EQ(at(done, 5000), (LedLevels{false, false, false}));
  EXPECT_EQ(at(done, 5399), (LedLevels{false, false, false}));
  EXPECT_EQ(at(done, 5400), (LedLevels{true, false, false}));
  EXPECT_EQ(at(done, 5550), (LedLevels{false, false, false}));
  EXPECT_EQ(at(done, 5700), (LedLevels{true, false, false}));
  EXPECT_EQ(at(done, 5000 + 1299), (LedLevels{false, false, false}));
  EXPECT_EQ(at(done, 5000 + 1300), (LedLevels{true, false, false}));  // solid again
  EXPECT_EQ(booth::ui::choice_cycle(3), milliseconds{1300});
  int edges = 0;
  bool before = false;
  for (std::int64_t t = 5000; t < 6300; ++t) {
    const bool now = at(done, t)[booth::ui::kReadyLed];
    if (now && !before) ++edges;
    before = now;
  }
  EXPECT_EQ(edges, 3);
}

TEST(Indicators, CapturingBlinksBusyFast) {
  const IndicatorState s{Indication::kCapturing};
  EXPECT_EQ(rising_edges(s, booth::ui::kBusyLed, 1000), 4);  // 250 ms period
  EXPECT_EQ(rising_edges(s, booth::ui::kReadyLed, 1000), 0);
  EXPECT_TRUE(at(s, 124)[booth::ui::kBusyLed]);
  EXPECT_FALSE(at(s, 125)[booth::ui::kBusyLed]);
}

TEST(Indicators, ProgressIsTheBlinkRate) {
  // 1600 ms at 0 % down to 400 ms at 100 %, in 4 steps of 300 ms.
  const booth::ui::LedPattern& row = booth::ui::led_patterns()[2];
  ASSERT_EQ(row.indication, Indication::kProcessing);
  EXPECT_EQ(booth::ui::pattern_period(row, 0.0), milliseconds{1600});
  EXPECT_EQ(booth::ui::pattern_period(row, 0.24), milliseconds{1600});
  EXPECT_EQ(booth::ui::pattern_period(row, 0.25), milliseconds{1300});
  EXPECT_EQ(booth::ui::pattern_period(row, 0.5), milliseconds{1000});
  EXPECT_EQ(booth::ui::pattern_period(row, 0.99), milliseconds{700});
  EXPECT_EQ(booth::ui::pattern_period(row, 1.0), milliseconds{400});
  EXPECT_EQ(booth::ui::pattern_period(row, 7.0), milliseconds{400});    // clamped
  EXPECT_EQ(booth::ui::pattern_period(row, -1.0), milliseconds{1600});  // clamped
  // Over 4.8 s: 3 blinks at 0 %, 12 at 100 %; faster as it grows.
  int last = 0;
  for (const double p : {0.0, 0.25, 0.5, 0.75, 1.0}) {
    const int blinks = rising_edges({Indication::kProcessing, p}, booth::ui::kBusyLed, 4800);
    EXPECT_GT(blinks, last) << "progress " << p;
    last = blinks;
  }
  EXPECT_EQ(rising_edges({Indication::kProcessing, 0.0}, booth::ui::kBusyLed, 4800), 3);
  EXPECT_EQ(last, 12);
}

TEST(Indicators, ExportingIsSolidBusyWhateverItsProgress) {
  for (const double p : {0.0, 0.5, 1.0}) {
    const IndicatorState s{Indication::kExporting, p};
    for (std::int64_t t = 0; t < 4000; t += 7) {
      EXPECT_EQ(at(s, t), (LedLevels{false, true, false})) << "progress " << p << " at " << t;
    }
  }
}

TEST(Indicators, DoneIsSolidGreen) {
  const IndicatorState s{Indication::kDone};
  for (const std::int64_t t : {0, 1, 999, 123456789}) {
    EXPECT_EQ(at(s, t), (LedLevels{true, false, false})) << t;
    EXPECT_EQ(booth::ui::rgb_colour(s, milliseconds{t}), (booth::ui::Rgb{0, 255, 0}));
  }
}

TEST(Indicators, ErrorBlinksItsCountThenPauses) {
  for (int code = 1; code <= static_cast<int>(booth::ui::kLastErrorCode); ++code) {
    const auto e = static_cast<ErrorCode>(code);
    const IndicatorState s{Indication::kError, 0.0, e};
    const std::int64_t cycle = booth::ui::error_cycle(e).count();
    EXPECT_EQ(cycle, code * 500 + 1500);
    // One cycle holds exactly blink_count blinks of the red LED, nothing on the others.
    EXPECT_EQ(rising_edges(s, booth::ui::kErrorLed, cycle), code) << booth::ui::error_name(e);
    EXPECT_EQ(rising_edges(s, booth::ui::kReadyLed, cycle), 0);
    EXPECT_EQ(rising_edges(s, booth::ui::kBusyLed, cycle), 0);
    // The pause: dark from the end of the last blink's on-time to the end of the cycle.
    for (std::int64_t t = code * 500 - 250; t < cycle; t += 50) {
      EXPECT_FALSE(at(s, t)[booth::ui::kErrorLed]) << code << " at " << t;
    }
    EXPECT_TRUE(at(s, cycle)[booth::ui::kErrorLed]);  // and again
    EXPECT_EQ(booth::ui::rgb_colour(s, milliseconds{0}), booth::ui::kErrorColour);
  }
}

TEST(Indicators, ErrorWithoutCodeShowsInternal) {
  const IndicatorState s{Indication::kError};
  EXPECT_EQ(
      rising_edges(s, booth::ui::kErrorLed, 10000 /* > one cycle of 8 */),
      rising_edges({Indication::kError, 0.0, ErrorCode::kInternal}, booth::ui::kErrorLed, 10000));
}

TEST(Indicators, CountsAndNamesAreUnique) {
  std::set<int> counts;
  std::set<std::string> names;
  for (int code = 1; code <= static_cast<int>(booth::ui::kLastErrorCode); ++code) {
    const auto e = static_cast<ErrorCode>(code);
    EXPECT_EQ(booth::ui::blink_count(e), code);
    counts.insert(booth::ui::blink_count(e));
    names.insert(std::string(booth::ui::error_name(e)));
  }
  EXPECT_EQ(counts.size(), 10u);
  EXPECT_EQ(names.size(), 10u);
  EXPECT_EQ(booth::ui::blink_count(ErrorCode::kNone), 0);
}

TEST(Indicators, EveryStateButErrorHasARowAndNegativeTimeIsZero) {
  for (const Indication i : {Indication::kIdle, Indication::kCapturing, Indication::kProcessing,
                             Indication::kExporting, Indication::kDone}) {
    bool found = false;
    for (const booth::ui::LedPattern& row : booth::ui::led_patterns()) {
      found = found || row.indication == i;
      EXPECT_LT(row.led, booth::ui::kLedCount);
      EXPECT_GE(row.duty, 0.0);
      EXPECT_LE(row.duty, 1.0);
      EXPECT_LE(row.fastest_period, row.period);
    }
    EXPECT_TRUE(found) << booth::ui::indication_name(i);
    EXPECT_EQ(booth::ui::led_levels({i}, nanoseconds{-5}),
              booth::ui::led_levels({i}, nanoseconds{0}));
  }
}

}  // namespace
