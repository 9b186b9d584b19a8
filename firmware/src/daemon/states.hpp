// SPDX-License-Identifier: Apache-2.0
#pragma once
// boothd's session states and the events that move them (docs/architecture.md, "The booth's
// states"): the names the log and the status line print, the LED indication of each state, and the
// event value the threads post to the daemon's queue. Internal to booth_firmware (daemon.cpp's
// state table).

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <utility>

#include "booth/ui/indicators.hpp"

namespace booth::firmware {

enum class State { kIdle, kCapturing, kProcessing, kExporting, kDone, kError };

inline std::string_view state_name(State s) {
  switch (s) {
    case State::kIdle:
      return "Idle";
    case State::kCapturing:
      return "Capturing";
    case State::kProcessing:
      return "Processing";
    case State::kExporting:
      return "Exporting";
    case State::kDone:
      return "Done";
    case State::kError:
      return "Error";
  }
  return "?";
}

inline ui::Indication indication(State s) {
  switch (s) {
    case State::kIdle:
      return ui::Indication::kIdle;
    case State::kCapturing:
      return ui::Indication::kCapturing;
    case State::kProcessing:
      return ui::Indication::kProcessing;
    case State::kExporting:
      return ui::Indication::kExporting;
    case State::kDone:
      return ui::Indication::kDone;
    case State::kError:
      return ui::Indication::kError;
  }
  return ui::Indication::kError;
}

enum class EventKind {
  kStart,         // boothd started: resume the spool's jobs
  kPress,         // short press of the button
  kLongPress,     // long press: eject
  kCaptured,      // the capture of `job` is in the spool
  kProgress,      // processing progress: `progress`, `text` = stage
  kProcessed,     // `job`'s LOD set is built
  kExported,      // `job` is on the stick, verified
  kFailed,        // the worker's task failed: `code`, `text`
  kCancelled,     // the worker stopped on a cancel
  kStickChanged,  // a stick arrived (`present`) or went
  kCameraChanged,
  kTimeout,  // the state's timeout passed (Done, Error)
  kBody,     // a press of the body button: the next body for the next scan
};

inline std::string_view event_name(EventKind k) {
  constexpr std::array<std::string_view, 13> names = {
      "start",  "press",     "long-press", "captured", "progress", "processed", "exported",
      "failed", "cancelled", "stick",      "camera",   "timeout",  "body"};
  return names[static_cast<std::size_t>(k)];
}

struct Event {
  explicit Event(EventKind k, std::string j = {}, double p = 0.0,
                 ui::ErrorCode c = ui::ErrorCode::kNone, std::string t = {}, bool pr = false)
      : kind(k), job(std::move(j)), progress(p), code(c), text(std::move(t)), present(pr) {}
  EventKind kind = EventKind::kStart;
  std::string job;
  double progress = 0.0;
  ui::ErrorCode code = ui::ErrorCode::kNone;
  std::string text;
  bool present = false;
};

}  // namespace booth::firmware
