// SPDX-License-Identifier: Apache-2.0
#pragma once
// What a press of the booth's one start button means: a short press (start, or cancel while busy)
// or a long press (eject: sync and unmount the stick). Fed with debounced edges and their times;
// a long press is recognised while the button is still held, once it has been down long enough.

#include <chrono>
#include <optional>

namespace booth::ui {

enum class Gesture { kPress, kLongPress };

struct GestureOptions {
  std::chrono::milliseconds long_press{2000};  // held at least this long: a long press
};

class GestureRecognizer {
 public:
  explicit GestureRecognizer(GestureOptions options = {});
  // A debounced edge at time t (monotonic). A release shorter than long_press yields kPress.
  std::optional<Gesture> on_edge(bool pressed, std::chrono::nanoseconds t);
  // Called when no edge came: yields kLongPress once, when the button has been held long enough.
  std::optional<Gesture> on_tick(std::chrono::nanoseconds t);

 private:
  GestureOptions options_;
  bool down_ = false;
  bool long_fired_ = false;
  std::chrono::nanoseconds down_since_{};
};

}  // namespace booth::ui
