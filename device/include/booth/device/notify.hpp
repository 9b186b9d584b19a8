// SPDX-License-Identifier: Apache-2.0
#pragma once
// The service manager: systemd's notify protocol (READY=1, STATUS=..., WATCHDOG=1, STOPPING=1)
// through libsystemd (notify.cpp is the one <systemd/sd-daemon.h> user). Outside systemd
// (no NOTIFY_SOCKET) every call is a cheap no-op, so the same daemon runs from a terminal.

#include <chrono>
#include <optional>
#include <string_view>

namespace booth::device {

class ServiceNotifier {
 public:
  ServiceNotifier();  // reads NOTIFY_SOCKET and WATCHDOG_USEC once

  [[nodiscard]] bool under_systemd() const { return enabled_; }
  // The interval at which watchdog() must be called (half of WatchdogSec), when enabled.
  [[nodiscard]] std::optional<std::chrono::microseconds> watchdog_interval() const {
    return watchdog_;
  }
  void ready() const;
  void status(std::string_view text) const;
  void watchdog() const;
  void stopping() const;

 private:
  bool enabled_ = false;
  std::optional<std::chrono::microseconds> watchdog_;
};

// True when stderr is connected to the journal (JOURNAL_STREAM matches it): the daemon then logs
// to the journal with priorities instead of to the terminal.
[[nodiscard]] bool stderr_is_journal();

}  // namespace booth::device
