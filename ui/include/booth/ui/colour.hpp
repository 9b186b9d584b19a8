// SPDX-License-Identifier: Apache-2.0
#pragma once
// An 8-bit sRGB colour: an RGB LED's, a background's, a caption's.

#include <cstdint>

namespace booth::ui {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

}  // namespace booth::ui
