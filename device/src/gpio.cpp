// SPDX-License-Identifier: Apache-2.0
// The GPIO factory and the simulated twin: buttons that replay a script of presses on the steady
// clock, LEDs that record every change.

#include "booth/device/gpio.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <thread>

#include "gpio_backends.hpp"

namespace booth::device {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::nanoseconds;

constexpr nanoseconds kShortPress = std::chrono::milliseconds(100);
constexpr nanoseconds kLongPress = std::chrono::milliseconds(2500);

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::string seconds_text(nanoseconds t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f s", std::chrono::duration<double>(t).count());
  return buf;
}

[[noreturn]] void script_error(std::string_view script, std::size_t index, std::string_view event,
                               const std::string& reason) {
  throw GpioError("gpio-sim script \"" + std::string(script) + "\": event " +
                  std::to_string(index + 1) + " \"" + std::string(event) + "\": " + reason);
}

// "0.5s", "250ms" -> nanoseconds; std::nullopt with `reason` set when malformed.
std::optional<nanoseconds> parse_time(std::string_view text, std::string& reason) {
  double scale = 0;
  std::string_view number;
  if (text.ends_with("ms")) {
    scale = 1e6;
    number = text.substr(0, text.size() - 2);
  } else if (text.ends_with("s")) {
    scale = 1e9;
    number = text.substr(0, text.size() - 1);
  } else {
    reason = "time \"" + std::string(text) + "\" needs a unit (ms or s)";
    return std::nullopt;
  }
  double value = 0;
  const auto* end = number.data() + number.size();
  const auto [ptr, ec] = std::from_chars(number.data(), end, value);
  if (number.empty() || ec != std::errc() || ptr != end || !std::isfinite(value)) {
    reason = "time \"" + std::string(text) + "\" is not a number followed by ms or s";
    return std::nullopt;
  }
  if (value < 0 || value * scale > 1e18) {
    reason = "time \"" + std::string(text) + "\" is out of range (0 to 10^9 s)";
    return std::nullopt;
  }
  return nanoseconds(std::llround(value * scale));
}

class SimButtons final : public Buttons {
 public:
  explicit SimButtons(std::vector<ButtonEdge> edges)
      : edges_(std::move(edges)), start_(Clock::now()) {}

  std::optional<ButtonEdge> wait_edge(std::chrono::milliseconds timeout) override {
    const auto wake = Clock::now() + timeout;
    if (next_ < edges_.size()) {
      const auto due = start_ + edges_[next_].time;
      if (due <= wake) {
        std::this_thread::sleep_until(due);
        return edges_[next_++];
      }
    }
    std::this_thread::sleep_until(wake);
    return std::nullopt;
  }

  GpioTime now() const override { return Clock::now() - start_; }

 private:
  std::vector<ButtonEdge> edges_;
  std::size_t next_ = 0;
  Clock::time_point start_;
};

class SimLeds final : public Leds {
 public:
  explicit SimLeds(const LedOptions& options) : on_(options.count, false), start_(Clock::now()) {
    if (!options.log_path.empty()) {
      log_.open(options.log_path, std::ios::out | std::ios::trunc);
      if (!log_) {
        throw GpioError("gpio-sim LEDs: open log \"" + options.log_path +
                        "\": " + std::strerror(errno));
      }
    }
  }

  std::size_t count() const override { return on_.size(); }

  void set(std::size_t index, bool on) override {
    if (index >= on_.size()) {
      throw std::out_of_range("gpio-sim LEDs: set LED " + std::to_string(index) + ": only " +
                              std::to_string(on_.size()) + " LEDs");
    }
    const std::lock_guard lock(mutex_);
    if (on_[index] == on) return;
    on_[index] = on;
    const GpioTime t = Clock::now() - start_;
    changes_.push_back({t, index, on});
    if (log_.is_open()) {
      char line[64];
      std::snprintf(line, sizeof line, "%.3f %zu %d\n", std::chrono::duration<double>(t).count(),
                    index, on ? 1 : 0);
      log_ << line << std::flush;
    }
  }

  std::vector<LedChange> changes() const {
    const std::lock_guard lock(mutex_);
    return changes_;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<bool> on_;
  std::vector<LedChange> changes_;
  std::ofstream log_;
  Clock::time_point start_;
};

}  // namespace

std::vector<ButtonEdge> parse_press_script(std::string_view script, std::size_t buttons) {
  struct Held {
    bool down = false;        // held by a raw "down" without its "up" yet
    nanoseconds free_from{};  // a press or long press releases it at this time
  };
  std::vector<Held> held;
  std::vector<ButtonEdge> edges;
  nanoseconds previous{};
  std::size_t index = 0;
  std::string_view rest = script;
  if (trim(script).empty()) return edges;
  while (true) {
    const auto comma = rest.find(',');
    const std::string_view event = trim(rest.substr(0, comma));
    if (event.empty()) script_error(script, index, event, "empty event");

    std::string_view body = event;
    std::size_t button = 0;
    if (body.starts_with('b')) {
      const auto colon = body.find(':');
      if (colon == std::string_view::npos) {
        script_error(script, index, event, "expected \"bN:\" before the action");
      }
      const std::string_view digits = body.substr(1, colon - 1);
      const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), button);
      if (digits.empty() || ec != std::errc() || ptr != digits.data() + digits.size()) {
        script_error(script, index, event,
                     "button \"" + std::string(digits) + "\" is not a number (b0, b1, ...)");
      }
      if (buttons != 0 && button >= buttons) {
        script_error(script, index, event,
                     "button " + std::to_string(button) + " does not exist (" +
                         std::to_string(buttons) + " buttons)");
      }
      body = body.substr(colon + 1);
    }
    const auto at = body.find('@');
    if (at == std::string_view::npos) {
      script_error(script, index, event, "expected ACTION@TIME, e.g. \"start@0.5s\"");
    }
    const std::string_view action = trim(body.substr(0, at));
    std::string reason;
    const auto time = parse_time(trim(body.substr(at + 1)), reason);
    if (!time) script_error(script, index, event, reason);
    if (*time < previous) {
      script_error(script, index, event,
                   "at " + seconds_text(*time) + ", before the previous event at " +
                       seconds_text(previous) + " (events must be in time order)");
    }
    previous = *time;
    if (held.size() <= button) held.resize(button + 1);
    Held& h = held[button];
    const std::string b = "button " + std::to_string(button);

    if (action == "start" || action == "cancel" || action == "press" || action == "long" ||
        action == "down") {
      if (h.down) script_error(script, index, event, b + " is already down");
      if (*time < h.free_from) {
        script_error(script, index, event, b + " is still held until " + seconds_text(h.free_from));
      }
      edges.push_back({button, true, *time});
      if (action == "down") {
        h.down = true;
      } else {
        const nanoseconds up = *time + (action == "long" ? kLongPress : kShortPress);
        edges.push_back({button, false, up});
        h.free_from = up;
      }
    } else if (action == "up") {
      if (!h.down) script_error(script, index, event, b + " is not down");
      h.down = false;
      edges.push_back({button, false, *time});
    } else {
      script_error(script, index, event,
                   "unknown action \"" + std::string(action) +
                       "\" (expected start, cancel, press, long, down or up)");
    }
    ++index;
    if (comma == std::string_view::npos) break;
    rest = rest.substr(comma + 1);
  }
  // A press's release may come after later events on other buttons.
  std::stable_sort(edges.begin(), edges.end(),
                   [](const ButtonEdge& a, const ButtonEdge& b) { return a.time < b.time; });
  return edges;
}

std::vector<std::string> gpio_backend_names() {
  return {"gpiod", "sim"};
}

std::optional<GpioBias> parse_gpio_bias(std::string_view name) {
  if (name == "as-is") return GpioBias::kAsIs;
  if (name == "disable") return GpioBias::kDisable;
  if (name == "pull-up") return GpioBias::kPullUp;
  if (name == "pull-down") return GpioBias::kPullDown;
  return std::nullopt;
}

namespace {
[[noreturn]] void unknown_backend(std::string_view what, std::string_view name) {
  std::string names;
  for (const auto& n : gpio_backend_names()) names += (names.empty() ? "" : ", ") + n;
  throw std::invalid_argument(std::string(what) + " '" + std::string(name) +
                              "': unknown backend (available: " + names + ")");
}
}  // namespace

std::unique_ptr<Buttons> open_buttons(std::string_view backend, const ButtonOptions& options) {
  if (backend == "gpiod") return gpiod_backend::open_buttons(options);
  if (backend == "sim") {
    return std::make_unique<SimButtons>(parse_press_script(options.script, options.lines.size()));
  }
  unknown_backend("gpio buttons", backend);
}

std::unique_ptr<Leds> open_leds(std::string_view backend, const LedOptions& options) {
  if (backend == "gpiod") return gpiod_backend::open_leds(options);
  if (backend == "sim") return std::make_unique<SimLeds>(options);
  unknown_backend("gpio LEDs", backend);
}

std::vector<LedChange> recorded_changes(const Leds& leds) {
  if (const auto* sim = dynamic_cast<const SimLeds*>(&leds)) return sim->changes();
  return {};
}

}  // namespace booth::device
