// SPDX-License-Identifier: Apache-2.0
// The start button's gestures: see gestures.hpp.

#include "booth/ui/gestures.hpp"

namespace booth::ui {

GestureRecognizer::GestureRecognizer(GestureOptions options) : options_(options) {}

std::optional<Gesture> GestureRecognizer::on_edge(bool pressed, std::chrono::nanoseconds t) {
  if (pressed == down_) return std::nullopt;  // a repeated edge (a lost one in between): no news
  down_ = pressed;
  if (pressed) {
    down_since_ = t;
    long_fired_ = false;
    return std::nullopt;
  }
  if (long_fired_) return std::nullopt;  // already reported while held
  // Released after long_press without a tick in between: still a long press, reported now.
  return t - down_since_ >= options_.long_press ? Gesture::kLongPress : Gesture::kPress;
}

std::optional<Gesture> GestureRecognizer::on_tick(std::chrono::nanoseconds t) {
  if (!down_ || long_fired_ || t - down_since_ < options_.long_press) return std::nullopt;
  long_fired_ = true;
  return Gesture::kLongPress;
}

}  // namespace booth::ui
