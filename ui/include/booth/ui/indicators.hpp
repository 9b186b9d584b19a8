// SPDX-License-Identifier: Apache-2.0
#pragma once
// What the LEDs show in each state of the booth, as data: every pattern is a table row (period,
// duty, which LED, colour where an RGB LED is fitted), and errors blink a count that the README's
// table explains (ui/README.md, "LED patterns"). Pure functions of the time: tests run them
// against a fake clock.

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "booth/ui/colour.hpp"

namespace booth::ui {

// The states as the LEDs see them (firmware maps its session states onto these).
enum class Indication { kIdle, kCapturing, kProcessing, kExporting, kDone, kError };

[[nodiscard]] std::string_view indication_name(Indication indication);  // "idle", "capturing", ...

// Why the booth is in Error; each has its blink count (1-based, unique) and a name.
enum class ErrorCode {
  kNone = 0,
  kNoCamera,      // no depth camera found, or it went away
  kTrackingLost,  // reconstruction lost track of the subject
  kStickMissing,  // no USB stick to export to
  kStickFull,     // the stick has no room for the set
  kStickRemoved,  // the stick went away (or failed) during the export
  kOverBudget,    // the scan does not fit the memory budget
  kSpoolFull,     // the board's spool has no room for a new scan
  kInternal,      // anything else: see the log
  // The stick cannot take the set: read-only, a damaged file system, or what is on it is not the
  // booth's (a link, an index.json that is garbage or names the booth never makes). Last so that
  // the counts above stay what the booths in the field blink.
  kStickUnusable,
  // A replayed recording that cannot be used: it will not open, is empty or truncated (too few
  // frames for a scan), or a frame is corrupt. Not "no camera": there is no cable to check.
  kRecordingUnusable,
};
inline constexpr ErrorCode kLastErrorCode = ErrorCode::kRecordingUnusable;

// The number of red blinks before each pause: the enum's value (kNoCamera 1 ... kInternal 8,
// kStickUnusable 9, kRecordingUnusable 10); 0 for kNone.
[[nodiscard]] int blink_count(ErrorCode code);
[[nodiscard]] std::string_view error_name(ErrorCode code);  // "no camera", "stick full", ...

// The booth's LEDs: ready (green), busy (amber), error (red). An RGB LED, where fitted, shows the
// same as one colour (rgb_colour below).
inline constexpr std::size_t kLedCount = 3;
inline constexpr std::size_t kReadyLed = 0;
inline constexpr std::size_t kBusyLed = 1;
inline constexpr std::size_t kErrorLed = 2;
using LedLevels = std::array<bool, kLedCount>;

// One row of the pattern table: while the booth shows `indication`, LED `led` is lit for the
// first `duty` of every period. A zero period is solid (lit all the time). Where the state has a
// progress, the period steps from `period` at progress 0 down to `fastest_period` at progress 1
// in kProgressSteps equal steps (quantised so that a progress update moves the phase rarely and a
// person can tell the rates apart); otherwise fastest_period == period.
struct LedPattern {
  Indication indication;
  std::size_t led;
  std::chrono::milliseconds period;
  std::chrono::milliseconds fastest_period;
  double duty;  // 0..1, of the period
  Rgb colour;   // the RGB LED's colour for this row
  std::string_view meaning;
};

inline constexpr int kProgressSteps = 4;  // 5 rates: progress 0, 25, 50, 75 and 100 %

// The table, one row per lit LED and state; Error has no row (see below). Ordered by Indication.
[[nodiscard]] std::span<const LedPattern> led_patterns();

// The error pattern: the error LED blinks blink_count(code) times (on kErrorBlinkOn, off
// kErrorBlinkOff), then stays dark for kErrorPause, and repeats. The other LEDs are dark.
inline constexpr std::chrono::milliseconds kErrorBlinkOn{250};
inline constexpr std::chrono::milliseconds kErrorBlinkOff{250};
inline constexpr std::chrono::milliseconds kErrorPause{1500};
inline constexpr Rgb kErrorColour{255, 0, 0};
// One cycle of the error pattern for `code`: count * (on + off) + pause. Zero for kNone.
[[nodiscard]] std::chrono::milliseconds error_cycle(ErrorCode code);

// A body chosen with the body button (Idle and Done): all LEDs go dark for kChoicePause, then the
// ready LED blinks the body's place in the list (1 = the first) quickly, once; then the state's
// pattern comes back.
inline constexpr std::chrono::milliseconds kChoiceBlinkOn{150};
inline constexpr std::chrono::milliseconds kChoiceBlinkOff{150};
inline constexpr std::chrono::milliseconds kChoicePause{400};  // dark before the blinks

struct IndicatorState {
  Indication indication = Indication::kIdle;
  double progress = 0.0;  // 0..1 (clamped), Processing only: faster blinking as it grows
  ErrorCode error = ErrorCode::kNone;    // kError only; kError with kNone blinks as kInternal
  int choice_blinks = 0;                 // > 0: a body was just chosen (its place in the list) ...
  std::chrono::nanoseconds choice_at{};  // ... at this time since the state was entered
};

// How long the confirmation of a choice of `blinks` shows: pause + blinks * (on + off).
[[nodiscard]] std::chrono::milliseconds choice_cycle(int blinks);

// The period of `pattern` at `progress` (clamped to 0..1), quantised as LedPattern says.
[[nodiscard]] std::chrono::milliseconds pattern_period(const LedPattern& pattern, double progress);

// The LED levels at time `t` since the state was entered (t < 0 counts as 0). O(rows).
[[nodiscard]] LedLevels led_levels(const IndicatorState& state, std::chrono::nanoseconds t);

// What a single RGB LED shows at `t`: the colour of the lit LED that matters most (error, then
// busy, then ready), black when none is lit.
[[nodiscard]] Rgb rgb_colour(const IndicatorState& state, std::chrono::nanoseconds t);

}  // namespace booth::ui
