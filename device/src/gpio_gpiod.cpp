// SPDX-License-Identifier: Apache-2.0
// Buttons and LEDs on real GPIO lines through libgpiod's v1.6 C++ bindings (Debian 12). The one
// <gpiod.hpp> user: a move to libgpiod v2 (line_request / line_config) rewrites this file only.

#include <poll.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <deque>
#include <gpiod.hpp>
#include <map>
#include <system_error>

#include "booth/device/debounce.hpp"
#include "gpio_backends.hpp"

namespace booth::device::gpiod_backend {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::nanoseconds;

constexpr const char* kConsumer = "boothd";

std::string line_label(const GpioLine& l) {
  return l.chip + "/" + (l.name.empty() ? std::to_string(l.offset) : l.name);
}

[[noreturn]] void fail(const GpioLine& l, std::string_view operation, const std::string& reason) {
  throw GpioError(line_label(l) + ": " + std::string(operation) + ": " + reason);
}

// Chips are opened once each (by name, path, label or number: gpiod's lookup) and shared by their
// lines; a gpiod::line keeps its chip open.
class ChipCache {
 public:
  gpiod::chip& get(const GpioLine& l) {
    auto it = chips_.find(l.chip);
    if (it != chips_.end()) return it->second;
    try {
      gpiod::chip chip(l.chip, gpiod::chip::OPEN_LOOKUP);
      if (!chip) fail(l, "open chip", "not found");
      return chips_.emplace(l.chip, std::move(chip)).first->second;
    } catch (const std::system_error& e) {
      fail(l, "open chip",
           e.code().message() + " (is \"" + l.chip +
               "\" a gpiochip name, /dev path, label or number? see gpiodetect)");
    } catch (const std::exception& e) {
      if (dynamic_cast<const GpioError*>(&e)) throw;
      fail(l, "open chip", e.what());
    }
  }

 private:
  std::map<std::string, gpiod::chip> chips_;
};

gpiod::line find_line(ChipCache& chips, const GpioLine& l) {
  gpiod::chip& chip = chips.get(l);
  gpiod::line line;
  try {
    if (!l.name.empty()) {
      line = chip.find_line(l.name);
      if (!line) fail(l, "find line", "no line of that name on the chip (see gpioinfo)");
    } else {
      if (l.offset < 0) fail(l, "find line", "neither a name nor an offset >= 0");
      if (static_cast<unsigned>(l.offset) >= chip.num_lines()) {
        fail(l, "find line",
             "offset out of range (the chip has " + std::to_string(chip.num_lines()) + " lines)");
      }
      line = chip.get_line(static_cast<unsigned>(l.offset));
    }
  } catch (const std::system_error& e) {
    fail(l, "find line", e.code().message());
  } catch (const GpioError&) {
    throw;
  } catch (const std::exception& e) {
    fail(l, "find line", e.what());
  }
  return line;
}

void request(gpiod::line& line, const GpioLine& l, int type, std::string_view what) {
  gpiod::line_request req;
  req.consumer = kConsumer;
  req.request_type = type;
  if (l.active_low) req.flags |= gpiod::line_request::FLAG_ACTIVE_LOW;
  if (type != gpiod::line_request::DIRECTION_OUTPUT) {
    switch (l.bias) {
      case GpioBias::kAsIs:
        break;
      case GpioBias::kDisable:
        req.flags |= gpiod::line_request::FLAG_BIAS_DISABLE;
        break;
      case GpioBias::kPullUp:
        req.flags |= gpiod::line_request::FLAG_BIAS_PULL_UP;
        break;
      case GpioBias::kPullDown:
        req.flags |= gpiod::line_request::FLAG_BIAS_PULL_DOWN;
        break;
    }
  }
  try {
    line.request(req, 0);
  } catch (const std::system_error& e) {
    fail(l, what,
         e.code().message() + (e.code().value() == EBUSY ? " (used by another program)" : ""));
  } catch (const std::exception& e) {
    fail(l, what, e.what());
  }
}

// Debounce (booth/device/debounce.hpp) per line; one poll(2) over every line's event fd.
class GpiodButtons final : public Buttons {
 public:
  explicit GpiodButtons(const ButtonOptions& options)
      : debounce_(options.debounce), start_(Clock::now()) {
    if (options.lines.empty()) throw GpioError("gpiod buttons: no lines configured");
    ChipCache chips;
    for (const auto& l : options.lines) {
      Button b;
      b.config = l;
      b.line = find_line(chips, l);
      request(b.line, l, gpiod::line_request::EVENT_BOTH_EDGES, "request edge events");
      bool level = false;
      try {
        level = b.line.get_value() != 0;
        b.fd = b.line.event_get_fd();
      } catch (const std::exception& e) {
        fail(l, "read", e.what());
      }
      b.debounce.emplace(level, debounce_);
      buttons_.push_back(std::move(b));
    }
  }

  ~GpiodButtons() override {
    for (auto& b : buttons_) {
      try {
        b.line.release();
      } catch (...) {  // releasing is best effort; the kernel frees the line on close anyway
      }
    }
  }

  std::optional<ButtonEdge> wait_edge(std::chrono::milliseconds timeout) override {
    const auto deadline = Clock::now() + timeout;
    while (true) {
      settle(now());
      if (!ready_.empty()) {
        const ButtonEdge e = ready_.front();
        ready_.pop_front();
        return e;
      }
      auto wake = deadline;
      for (const auto& b : buttons_) {
        if (const auto at = b.debounce->settle_at()) wake = std::min(wake, start_ + *at);
      }
      const auto left = wake - Clock::now();
      if (left <= nanoseconds::zero() && wake == deadline) return std::nullopt;
      const auto ms = std::chrono::ceil<std::chrono::milliseconds>(std::max(left, nanoseconds{}));
      std::vector<pollfd> fds;
      for (const auto& b : buttons_) fds.push_back({b.fd, POLLIN, 0});
      const int n = ::poll(fds.data(), fds.size(), static_cast<int>(ms.count()));
      if (n < 0) {
        if (errno == EINTR) continue;
        fail(buttons_.front().config, "poll", std::strerror(errno));
      }
      for (std::size_t i = 0; i < fds.size(); ++i) {
        if ((fds[i].revents & POLLIN) == 0) continue;
        Button& b = buttons_[i];
        gpiod::line_event ev;
        try {
          ev = b.line.event_read();
        } catch (const std::exception& e) {
          fail(b.config, "read event", e.what());
        }
        edge(i, ev.event_type == gpiod::line_event::RISING_EDGE, event_time(ev.timestamp));
      }
    }
  }

  GpioTime now() const override { return Clock::now() - start_; }

 private:
  struct Button {
    GpioLine config;
    gpiod::line line;
    int fd = -1;
    std::optional<Debouncer> debounce;
  };

  // The kernel stamps events with CLOCK_MONOTONIC (Linux >= 5.7), the steady clock's source; an
  // older kernel's CLOCK_REALTIME stamp is replaced by the time it was read.
  GpioTime event_time(nanoseconds kernel) const {
    const GpioTime t = kernel - start_.time_since_epoch();
    const GpioTime n = now();
    return (t < -std::chrono::seconds(1) || t > n) ? n : t;
  }

  void edge(std::size_t i, bool pressed, GpioTime t) {
    if (const auto level = buttons_[i].debounce->edge(pressed, t)) ready_.push_back({i, *level, t});
  }

  void settle(GpioTime t) {
    for (std::size_t i = 0; i < buttons_.size(); ++i) {
      Button& b = buttons_[i];
      const auto at = b.debounce->settle_at();
      if (!at || t < *at) continue;
      bool level = b.debounce->level();
      try {
        level = b.line.get_value() != 0;
      } catch (const std::exception& e) {
        fail(b.config, "read", e.what());
      }
      if (const auto changed = b.debounce->settle(level, t)) ready_.push_back({i, *changed, t});
    }
  }

  nanoseconds debounce_;
  Clock::time_point start_;
  std::vector<Button> buttons_;
  std::deque<ButtonEdge> ready_;
};

class GpiodLeds final : public Leds {
 public:
  explicit GpiodLeds(const LedOptions& options) {
    if (options.lines.empty()) throw GpioError("gpiod LEDs: no lines configured");
    ChipCache chips;
    for (const auto& l : options.lines) {
      gpiod::line line = find_line(chips, l);
      request(line, l, gpiod::line_request::DIRECTION_OUTPUT, "request output");
      lines_.push_back({l, std::move(line), false});
    }
  }

  ~GpiodLeds() override {
    for (auto& led : lines_) {
      try {
        led.line.set_value(0);
        led.line.release();
      } catch (...) {  // best effort: the kernel releases the line when the chip closes
      }
    }
  }

  std::size_t count() const override { return lines_.size(); }

  void set(std::size_t index, bool on) override {
    if (index >= lines_.size()) {
      throw std::out_of_range("gpiod LEDs: set LED " + std::to_string(index) + ": only " +
                              std::to_string(lines_.size()) + " LEDs");
    }
    Led& led = lines_[index];
    if (led.on == on) return;
    try {
      led.line.set_value(on ? 1 : 0);
    } catch (const std::system_error& e) {
      fail(led.config, "set value", e.code().message());
    }
    led.on = on;
  }

 private:
  struct Led {
    GpioLine config;
    gpiod::line line;
    bool on = false;
  };
  std::vector<Led> lines_;
};

}  // namespace

std::unique_ptr<Buttons> open_buttons(const ButtonOptions& options) {
  return std::make_unique<GpiodButtons>(options);
}

std::unique_ptr<Leds> open_leds(const LedOptions& options) {
  return std::make_unique<GpiodLeds>(options);
}

}  // namespace booth::device::gpiod_backend
