// SPDX-License-Identifier: Apache-2.0
#pragma once
// Software debounce of one input line, as the "gpiod" button backend applies it: a pure state
// machine on edge times, so that it is tested exactly without hardware.
//
// The first edge that changes the debounced level is reported at once (a press feels immediate)
// and opens a window of `window`; edges inside the window are bounce. If the line bounced, it must
// be read once more when the window closes (settle_at), so that a real change that happened during
// the bounce (a very short press) is not lost: settle() reports it then and opens a new window.

#include <chrono>
#include <optional>

#include "booth/device/gpio.hpp"

namespace booth::device {

class Debouncer {
 public:
  // `level`: the line's level when it was opened (true = active); `window` >= 0.
  Debouncer(bool level, std::chrono::nanoseconds window) : level_(level), window_(window) {}

  [[nodiscard]] bool level() const { return level_; }

  // A raw edge: the line went to `level` at `t` (times must not decrease). Returns the new
  // debounced level when this edge changes it, std::nullopt when it is bounce or no change.
  std::optional<bool> edge(bool level, GpioTime t) {
    if (changed_ && t - last_change_ < window_) {
      bounced_ = true;
      return std::nullopt;
    }
    if (level == level_) return std::nullopt;
    return change(level, t);
  }

  // When the line must be read and passed to settle(), if it bounced in the current window.
  [[nodiscard]] std::optional<GpioTime> settle_at() const {
    if (!bounced_) return std::nullopt;
    return last_change_ + window_;
  }

  // The line's level read at `t` >= *settle_at(). Returns the new debounced level when it differs.
  std::optional<bool> settle(bool level, GpioTime t) {
    bounced_ = false;
    if (level == level_) return std::nullopt;
    return change(level, t);
  }

 private:
  bool change(bool level, GpioTime t) {
    level_ = level;
    last_change_ = t;
    changed_ = true;
    return level;
  }

  bool level_;
  std::chrono::nanoseconds window_;
  GpioTime last_change_{};
  bool changed_ = false;  // no window is open before the first change
  bool bounced_ = false;
};

}  // namespace booth::device
