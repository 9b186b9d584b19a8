// SPDX-License-Identifier: Apache-2.0
#pragma once
// The backends behind open_buttons / open_leds (private to device/): the simulated twin in
// gpio.cpp, libgpiod in gpio_gpiod.cpp (the one <gpiod.hpp> user, so a move to libgpiod v2 touches
// one file).

#include <memory>

#include "booth/device/gpio.hpp"

namespace booth::device::gpiod_backend {
[[nodiscard]] std::unique_ptr<Buttons> open_buttons(const ButtonOptions& options);
[[nodiscard]] std::unique_ptr<Leds> open_leds(const LedOptions& options);
}  // namespace booth::device::gpiod_backend
