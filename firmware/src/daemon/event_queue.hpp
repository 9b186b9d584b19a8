// SPDX-License-Identifier: Apache-2.0
#pragma once
// Where the daemon's threads meet (STYLE.md 8): camera, GPIO and processing threads post typed
// events; the main loop takes them one at a time and runs the state machine. Unbounded, but the
// producers post a handful of events a second.

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <utility>

namespace booth::firmware {

template <typename Event>
class EventQueue {
 public:
  void post(Event event) {
    {
      const std::lock_guard lock(mutex_);
      events_.push_back(std::move(event));
    }
    ready_.notify_one();
  }

  // The next event, waiting up to `timeout`; nullopt when none came.
  std::optional<Event> wait_for(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    if (!ready_.wait_for(lock, timeout, [this] { return !events_.empty(); })) return std::nullopt;
    Event e = std::move(events_.front());
    events_.pop_front();
    return e;
  }

 private:
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<Event> events_;
};

}  // namespace booth::firmware
