// SPDX-License-Identifier: Apache-2.0
// The queue where boothd's threads meet (firmware/src/daemon/event_queue.hpp): events posted from
// several threads at once all arrive, once each and in the order each thread posted them, and an
// empty queue gives nullopt after its timeout. Under ThreadSanitizer (firmware/scripts/sanitize
// tsan) this is the queue's race check.

#include <gtest/gtest.h>

#include <chrono>
#include <optional>
#include <thread>
#include <vector>

#include "daemon/event_queue.hpp"

namespace booth::firmware {
namespace {

struct Posted {
  int producer = 0;
  int seq = 0;
};

TEST(EventQueue, EveryEventFromManyThreadsArrivesOnceInItsThreadsOrder) {
  constexpr int producers = 4;
  constexpr int per_producer = 5000;
  EventQueue<Posted> queue;
  std::vector<std::thread> threads;
  for (int p = 0; p < producers; ++p) {
    threads.emplace_back([&queue, p] {
      for (int i = 0; i < per_producer; ++i) queue.post({p, i});
    });
  }
  // The next sequence number expected from each producer: FIFO per producer, none lost or doubled.
  std::vector<int> next(producers, 0);
  for (int received = 0; received < producers * per_producer; ++received) {
    const std::optional<Posted> e = queue.wait_for(std::chrono::milliseconds(10000));
    ASSERT_TRUE(e.has_value()) << "after " << received << " events";
    ASSERT_GE(e->producer, 0);
    ASSERT_LT(e->producer, producers);
    ASSERT_EQ(e->seq, next[static_cast<std::size_t>(e->producer)]) << "producer " << e->producer;
    ++next[static_cast<std::size_t>(e->producer)];
  }
  for (auto& t : threads) t.join();
  EXPECT_FALSE(queue.wait_for(std::chrono::milliseconds(0)).has_value());
}

TEST(EventQueue, AnEmptyQueueTimesOutAndAPostWakesTheWaiter) {
  EventQueue<int> queue;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(queue.wait_for(std::chrono::milliseconds(50)).has_value());
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(50));

  // A waiter with a long timeout gets an event posted from another thread while it waits.
  std::thread poster([&queue] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    queue.post(7);
  });
  const std::optional<int> e = queue.wait_for(std::chrono::milliseconds(60000));
  poster.join();
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(*e, 7);
}

}  // namespace
}  // namespace booth::firmware
