// SPDX-License-Identifier: Apache-2.0
// The LED pattern table and its evaluation: see indicators.hpp and ui/README.md ("LED patterns").

#include "booth/ui/indicators.hpp"

#include <algorithm>
#include <cmath>

namespace booth::ui {
namespace {

using std::chrono::milliseconds;
using std::chrono::nanoseconds;

constexpr Rgb kGreen{0, 255, 0};
constexpr Rgb kAmber{255, 160, 0};

// Idle's slow blink is the "breathing" of docs/architecture.md on LEDs that are only on or
// off: slow enough not to read as activity. Capturing is faster than anything else so that "hold
// still, turning" is unmistakable. Exporting is solid, per docs/architecture.md: "writing, do not
// remove the stick" must not look like any blinking state, and an export takes seconds, so a rate
// would tell nothing.
constexpr LedPattern kPatterns[] = {
    {Indication::kIdle, kReadyLed, milliseconds{2000}, milliseconds{2000}, 0.5, kGreen,
     "ready: press the button to scan"},
    {Indication::kCapturing, kBusyLed, milliseconds{250}, milliseconds{250}, 0.5, kAmber,
     "capturing: turn slowly once; press to cancel"},
    {Indication::kProcessing, kBusyLed, milliseconds{1600}, milliseconds{400}, 0.5, kAmber,
     "processing: blinks faster as it progresses; press to cancel"},
    {Indication::kExporting, kBusyLed, milliseconds{0}, milliseconds{0}, 1.0, kAmber,
     "writing to the stick: do not remove it"},
    {Indication::kDone, kReadyLed, milliseconds{0}, milliseconds{0}, 1.0, kGreen,
     "done: take the stick"},
};

bool has_progress(Indication i) {
  return i == Indication::kProcessing;
}

// Lit for the first `duty` of each period; integer arithmetic on nanoseconds so that a fake clock
// lands on the edges where the table says.
bool lit(nanoseconds t, milliseconds period, double duty) {
  if (period.count() <= 0 || duty >= 1.0) return true;
  if (duty <= 0.0) return false;
  const nanoseconds p = period;
  const nanoseconds on{static_cast<std::int64_t>(std::llround(duty * double(p.count())))};
  return t % p < on;
}

ErrorCode shown_error(ErrorCode code) {
  return code == ErrorCode::kNone ? ErrorCode::kInternal : code;
}

}  // namespace

std::string_view indication_name(Indication indication) {
  switch (indication) {
    case Indication::kIdle:
      return "idle";
    case Indication::kCapturing:
      return "capturing";
    case Indication::kProcessing:
      return "processing";
    case Indication::kExporting:
      return "exporting";
    case Indication::kDone:
      return "done";
    case Indication::kError:
      return "error";
  }
  return "unknown";
}

int blink_count(ErrorCode code) {
  return static_cast<int>(code);
}

std::string_view error_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::kNone:
      return "none";
    case ErrorCode::kNoCamera:
      return "no camera";
    case ErrorCode::kTrackingLost:
      return "tracking lost";
    case ErrorCode::kStickMissing:
      return "stick missing";
    case ErrorCode::kStickFull:
      return "stick full";
    case ErrorCode::kStickRemoved:
      return "stick removed";
    case ErrorCode::kOverBudget:
      return "over memory budget";
    case ErrorCode::kSpoolFull:
      return "spool full";
    case ErrorCode::kInternal:
      return "internal error";
    case ErrorCode::kStickUnusable:
      return "stick unusable";
    case ErrorCode::kRecordingUnusable:
      return "recording unusable";
  }
  return "unknown";
}

std::span<const LedPattern> led_patterns() {
  return kPatterns;
}

milliseconds error_cycle(ErrorCode code) {
  if (code == ErrorCode::kNone) return milliseconds{0};
  return blink_count(code) * (kErrorBlinkOn + kErrorBlinkOff) + kErrorPause;
}

milliseconds pattern_period(const LedPattern& pattern, double progress) {
  if (pattern.fastest_period == pattern.period) return pattern.period;
  const double p = std::clamp(std::isnan(progress) ? 0.0 : progress, 0.0, 1.0);
  const auto step = static_cast<std::int64_t>(std::floor(p * kProgressSteps));
  const milliseconds span = pattern.period - pattern.fastest_period;
  return pattern.period - span * step / kProgressSteps;
}

std::chrono::milliseconds choice_cycle(int blinks) {
  if (blinks <= 0) return std::chrono::milliseconds{0};
  return blinks * (kChoiceBlinkOn + kChoiceBlinkOff) + kChoicePause;
}

LedLevels led_levels(const IndicatorState& state, nanoseconds t) {
  t = std::max(t, nanoseconds{0});
  LedLevels levels{};
  if (state.choice_blinks > 0 && t >= state.choice_at &&
      t - state.choice_at < nanoseconds(choice_cycle(state.choice_blinks))) {
    // Dark first, so that every blink is seen as one even where the LED was lit.
    const nanoseconds phase = t - state.choice_at - nanoseconds(kChoicePause);
    const nanoseconds blink = kChoiceBlinkOn + kChoiceBlinkOff;
    levels[kReadyLed] = phase >= nanoseconds{0} && phase % blink < nanoseconds(kChoiceBlinkOn);
    return levels;
  }
  if (state.indication == Indication::kError) {
    const ErrorCode code = shown_error(state.error);
    const nanoseconds phase = t % nanoseconds(error_cycle(code));
    const nanoseconds blink = kErrorBlinkOn + kErrorBlinkOff;
    levels[kErrorLed] =
        phase < blink * blink_count(code) && phase % blink < nanoseconds(kErrorBlinkOn);
    return levels;
  }
  for (const LedPattern& row : kPatterns) {
    if (row.indication != state.indication) continue;
    const double progress = has_progress(row.indication) ? state.progress : 0.0;
    levels[row.led] = levels[row.led] || lit(t, pattern_period(row, progress), row.duty);
  }
  return levels;
}

Rgb rgb_colour(const IndicatorState& state, nanoseconds t) {
  const LedLevels levels = led_levels(state, t);
  if (levels[kErrorLed]) return kErrorColour;
  for (const std::size_t led : {kBusyLed, kReadyLed}) {
    if (!levels[led]) continue;
    for (const LedPattern& row : kPatterns) {
      if (row.indication == state.indication && row.led == led) return row.colour;
    }
  }
  return Rgb{};
}

}  // namespace booth::ui
