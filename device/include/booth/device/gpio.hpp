// SPDX-License-Identifier: Apache-2.0
#pragma once
// Buttons and LEDs on GPIO lines. Two backends behind one interface each, chosen by name in
// open_buttons / open_leds:
//
//   "gpiod"  real lines through libgpiod (Debian 12: the v1.6 C++ API; gpio_gpiod.cpp is the one
//            <gpiod.hpp> user), by chip and line name or offset, active-low by default, with
//            software debounce on the button lines.
//   "sim"    the twin for tests and replays: buttons from a script of presses, LEDs that record
//            every change with its time.
//
// The button layer reports debounced edges only; what a press *means* (start, cancel, eject by a
// long press) is decided by the gesture recogniser in ui/, from these edges and their times.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>
#include "booth/config/errors.hpp"

namespace booth::device {

// A GPIO line could not be opened or used, or a simulation script is malformed. what() reads
// "<chip>/<line>: <operation>: <reason>" or "gpio-sim script \"...\": <reason>".
class GpioError : public booth::DeviceError {
 public:
  using booth::DeviceError::DeviceError;
};

// The line's bias, set when it is requested (libgpiod 1.5+, Linux 5.5+). A button wired to ground
// with active_low needs a pull-up: a Raspberry Pi's GPIO17 comes out of reset pulled *down*, and
// an input left as it is would read "pressed". kAsIs leaves whatever the firmware or device tree
// set (for boards with an external resistor, or a chip whose driver cannot bias; the kernel then
// ignores the request anyway). Outputs (LEDs) ignore it.
enum class GpioBias { kAsIs, kDisable, kPullUp, kPullDown };

// One line: the chip by name ("gpiochip0"), path ("/dev/gpiochip0") or label, and the line by
// name (as in the device tree, "GPIO17") or, when name is empty, by offset.
struct GpioLine {
  std::string chip = "gpiochip0";
  std::string name;
  int offset = -1;
  bool active_low = true;
  GpioBias bias = GpioBias::kAsIs;
};

// "as-is", "disable", "pull-up", "pull-down" (the config's gpio.button_bias); std::nullopt for any
// other name.
[[nodiscard]] std::optional<GpioBias> parse_gpio_bias(std::string_view name);

// Time on the steady clock since the backend was opened.
using GpioTime = std::chrono::nanoseconds;

struct ButtonEdge {
  std::size_t button = 0;  // index into the lines the buttons were opened with
  bool pressed = false;    // true: became active (pressed); false: released
  GpioTime time{};
};

class Buttons {
 public:
  virtual ~Buttons() = default;
  Buttons() = default;
  Buttons(const Buttons&) = delete;
  Buttons& operator=(const Buttons&) = delete;

  // Waits up to `timeout` for the next debounced edge on any button. std::nullopt on timeout.
  // Thread: one reader thread at a time.
  [[nodiscard]] virtual std::optional<ButtonEdge> wait_edge(std::chrono::milliseconds timeout) = 0;
  // The time now on this backend's clock (for gesture timeouts).
  [[nodiscard]] virtual GpioTime now() const = 0;
};

class Leds {
 public:
  virtual ~Leds() = default;
  Leds() = default;
  Leds(const Leds&) = delete;
  Leds& operator=(const Leds&) = delete;

  [[nodiscard]] virtual std::size_t count() const = 0;
  // Sets LED `index` (< count(), else std::out_of_range) on or off. Setting the level it already
  // has is a no-op. All LEDs are off when the bank is opened ("gpiod": and when it is closed).
  virtual void set(std::size_t index, bool on) = 0;
};

struct ButtonOptions {
  std::vector<GpioLine> lines;             // "gpiod": the button lines
  std::chrono::milliseconds debounce{30};  // edges closer than this are bounce
  // "sim": the script, comma-separated events on the time since open:
  //   "start@0.5s"        press and release (100 ms) of button 0 at 0.5 s
  //   "press@2s"          the same ("start", "cancel" and "press" are synonyms: a short press)
  //   "long@3s"           a long press (button held 2.5 s): the eject gesture
  //   "down@1s,up@1.2s"   raw edges
  //   "b1:press@4s"       on button 1
  // Times take the suffixes ms and s. Events must be in time order. wait_edge sleeps on the steady
  // clock until an edge is due, and the edge carries its scripted time exactly (not the wake-up).
  std::string script;
};

struct LedOptions {
  std::vector<GpioLine> lines;  // "gpiod": one line per LED, in index order
  std::size_t count = 3;        // "sim": how many LEDs
  // "sim": when not empty, every change is appended to this file as one line
  // "<seconds since open, 3 decimals> <index> <0|1>" and flushed.
  std::string log_path;
};

// Every change a simulated LED bank saw, for tests.
struct LedChange {
  GpioTime time{};
  std::size_t index = 0;
  bool on = false;
};

// The edges a "sim" script stands for, in time order (a press is down at its time, up 100 ms later;
// a long press up 2.5 s later), so that boothd can check --gpio-sim before it opens any device.
// `buttons` > 0 refuses events on button indices >= buttons; 0 allows any. Throws GpioError
// "gpio-sim script \"SCRIPT\": event N \"EVENT\": REASON" for an empty event, an unknown action, a
// time without ms or s, events out of time order, a press on a button still held, an up without a
// down. An empty script has no edges.
[[nodiscard]] std::vector<ButtonEdge> parse_press_script(std::string_view script,
                                                         std::size_t buttons = 0);

// {"gpiod", "sim"}.
[[nodiscard]] std::vector<std::string> gpio_backend_names();

// Throws std::invalid_argument for an unknown backend (listing the names), GpioError when a line
// cannot be requested or the script is malformed.
[[nodiscard]] std::unique_ptr<Buttons> open_buttons(std::string_view backend,
                                                    const ButtonOptions& options);
[[nodiscard]] std::unique_ptr<Leds> open_leds(std::string_view backend, const LedOptions& options);

// The changes recorded by a "sim" LED bank (empty for other backends).
[[nodiscard]] std::vector<LedChange> recorded_changes(const Leds& leds);

}  // namespace booth::device
