// SPDX-License-Identifier: Apache-2.0
// systemd's notify protocol through libsystemd: the one <systemd/sd-daemon.h> user.

#include "booth/device/notify.hpp"

#include <sys/stat.h>
#include <systemd/sd-daemon.h>

#include <charconv>
#include <cstdlib>
#include <string>

namespace booth::device {
namespace {

void send(bool enabled, const std::string& message) {
  // sd_notify's result is deliberately ignored: a lost notification must never stop the booth,
  // and a missed watchdog ping is what the watchdog is for.
  if (enabled) (void)sd_notify(0, message.c_str());
}

}  // namespace

ServiceNotifier::ServiceNotifier() {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  enabled_ = socket != nullptr && socket[0] != '\0';
  std::uint64_t usec = 0;
  // sd_watchdog_enabled checks WATCHDOG_PID too: a watchdog meant for another process is not ours.
  if (enabled_ && sd_watchdog_enabled(0, &usec) > 0 && usec > 0) {
    watchdog_ = std::chrono::microseconds(usec / 2);
  }
}

void ServiceNotifier::ready() const {
  send(enabled_, "READY=1");
}

void ServiceNotifier::status(std::string_view text) const {
  // One assignment per line in the protocol: a newline in the text would start another one.
  std::string line = "STATUS=";
  for (const char c : text) line += (c == '\n' || c == '\r') ? ' ' : c;
  send(enabled_, line);
}

void ServiceNotifier::watchdog() const {
  send(enabled_, "WATCHDOG=1");
}

void ServiceNotifier::stopping() const {
  send(enabled_, "STOPPING=1");
}

bool stderr_is_journal() {
  // JOURNAL_STREAM is "DEVICE:INODE" of the stream systemd connected stdout/stderr to; it is
  // inherited by children whose stderr may point elsewhere, hence the fstat comparison.
  const char* env = std::getenv("JOURNAL_STREAM");
  if (env == nullptr) return false;
  const std::string_view s(env);
  const auto colon = s.find(':');
  if (colon == std::string_view::npos) return false;
  unsigned long long dev = 0;
  unsigned long long ino = 0;
  const auto [p1, e1] = std::from_chars(s.data(), s.data() + colon, dev);
  const auto [p2, e2] = std::from_chars(s.data() + colon + 1, s.data() + s.size(), ino);
  if (e1 != std::errc() || p1 != s.data() + colon || e2 != std::errc() ||
      p2 != s.data() + s.size()) {
    return false;
  }
  struct stat st {};
  if (::fstat(2, &st) != 0) return false;
  return st.st_dev == dev && st.st_ino == ino;
}

}  // namespace booth::device
